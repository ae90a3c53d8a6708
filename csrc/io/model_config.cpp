#include "fslam/io/model_config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "fslam/util/check.h"

namespace fslam::io {
namespace {

const char* kModelDefaults = R"(model:
  prior: none               # foundationstereo | none
  prior_weights: ""         # training with foundationstereo: tools/convert_foundationstereo.py output
  corr_radius: 3            # correlation window half-size (grid pixels)
  corr_levels: 4            # correlation pyramid levels
  corr_scale: droid         # droid (both maps / 4) | inv_sqrt_dim (1/sqrt(C))
  motion_clamp: 64.0        # motion features clamped to ±this (grid pixels)
  fusion_blocks: 2          # residual blocks of the descriptor fusion (foundationstereo)
  tau_edge: 5.0             # reliability mask thresholds (grid pixels)
  tau_node: 5.0
  ba_steps: 2               # BA steps per flow update
  ba_ep: 0.1
  ba_lm: 1.0e-4
  ba_eta_factor: 1.0
  geometry: true            # Bi-Consistent BA (false: flow-only, as DROID-SLAM)
  geometry_tau: 1.0         # geometry residual gate (grid pixels)
  ba_weight_scale: 1.0e-3
  ba_min_disp: 1.0e-3
  fixed_poses: 2
  ba_implementation: torch  # torch (differentiable) | fused (inference kernels)
)";

corr::CorrScale parse_corr_scale(const std::string& name) {
  if (name == "droid") return corr::CorrScale::kDroid;
  if (name == "inv_sqrt_dim") return corr::CorrScale::kInvSqrtDim;
  throw Error("config key 'model.corr_scale': unknown value '" + name + "' (use droid or inv_sqrt_dim)");
}

const char* corr_scale_name(corr::CorrScale scale) {
  return scale == corr::CorrScale::kDroid ? "droid" : "inv_sqrt_dim";
}

// The shortest decimal text that reads back as exactly `value`, always with a '.' or an exponent so that YAML types
// it as a number rather than an integer.
std::string exact_number(double value) {
  char text[40];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(text, sizeof(text), "%.*g", digits, value);
    if (std::strtod(text, nullptr) == value) break;
  }
  std::string result = text;
  if (result.find_first_of(".eEn") == std::string::npos) result += ".0";
  return result;
}

}  // namespace

const char* model_config_defaults() {
  return kModelDefaults;
}

net::HybridFlowNetOptions model_options_from_config(const Config& c) {
  net::HybridFlowNetOptions o;
  try {
    o.prior = net::parse_prior_kind(c.get_string("model.prior"));
  } catch (const Error& error) {
    throw Error(std::string("config key 'model.prior': ") + error.what());
  }
  o.corr.radius = c.get_int("model.corr_radius");
  o.corr.levels = c.get_int("model.corr_levels");
  // The network is built from these before any weight is read (a model.fslam's config): bounded, so that a bad
  // file is an error rather than an allocation of (2r + 1)^2 channels per level or thousands of blocks.
  constexpr int64_t kMaxCorrRadius = 16, kMaxFusionBlocks = 64;
  FSLAM_CHECK(o.corr.radius >= 0 && o.corr.radius <= kMaxCorrRadius, "config key 'model.corr_radius' must be in [0, ",
              kMaxCorrRadius, "], got ", o.corr.radius);
  o.corr.scale = parse_corr_scale(c.get_string("model.corr_scale"));
  o.motion_clamp = c.get_double("model.motion_clamp");
  o.fusion_blocks = c.get_int("model.fusion_blocks");
  FSLAM_CHECK(o.fusion_blocks >= 0 && o.fusion_blocks <= kMaxFusionBlocks,
              "config key 'model.fusion_blocks' must be in [0, ", kMaxFusionBlocks, "], got ", o.fusion_blocks);
  o.reliability.tau_edge = c.get_double("model.tau_edge");
  o.reliability.tau_node = c.get_double("model.tau_node");
  o.ba.steps = c.get_int("model.ba_steps");
  o.ba.ep = c.get_double("model.ba_ep");
  o.ba.lm = c.get_double("model.ba_lm");
  o.ba.eta_factor = c.get_double("model.ba_eta_factor");
  o.ba.use_geometry = c.get_bool("model.geometry");
  o.ba.geometry_tau = c.get_double("model.geometry_tau");
  o.ba.weight_scale = c.get_double("model.ba_weight_scale");
  o.ba.min_disp = c.get_double("model.ba_min_disp");
  o.ba.fixed_poses = c.get_int("model.fixed_poses");
  try {
    o.ba.implementation = ba::parse_implementation(c.get_string("model.ba_implementation"));
    o.check();
  } catch (const Error& error) {
    throw Error(std::string("config section 'model': ") + error.what());
  }
  return o;
}

net::HybridFlowNetOptions model_options_from_yaml(const std::string& yaml_text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& error) {
    throw Error("malformed YAML in " + origin + " at line " + std::to_string(error.mark.line + 1) + ": " + error.msg);
  }
  Config config(kModelDefaults, "defaults of the model section");
  if (root.IsMap() && root["model"].IsDefined()) {
    YAML::Node section;
    section["model"] = root["model"];
    YAML::Emitter out;
    out << section;
    config.merge_yaml(out.c_str(), origin);
  }
  return model_options_from_config(config);
}

std::string model_config_yaml(const net::HybridFlowNetOptions& o) {
  std::ostringstream out;
  out << "model:\n"
      << "  prior: " << net::prior_kind_name(o.prior) << "\n"
      << "  prior_weights: \"\"\n"
      << "  corr_radius: " << o.corr.radius << "\n"
      << "  corr_levels: " << o.corr.levels << "\n"
      << "  corr_scale: " << corr_scale_name(o.corr.scale) << "\n"
      << "  motion_clamp: " << exact_number(o.motion_clamp) << "\n"
      << "  fusion_blocks: " << o.fusion_blocks << "\n"
      << "  tau_edge: " << exact_number(o.reliability.tau_edge) << "\n"
      << "  tau_node: " << exact_number(o.reliability.tau_node) << "\n"
      << "  ba_steps: " << o.ba.steps << "\n"
      << "  ba_ep: " << exact_number(o.ba.ep) << "\n"
      << "  ba_lm: " << exact_number(o.ba.lm) << "\n"
      << "  ba_eta_factor: " << exact_number(o.ba.eta_factor) << "\n"
      << "  geometry: " << (o.ba.use_geometry ? "true" : "false") << "\n"
      << "  geometry_tau: " << exact_number(o.ba.geometry_tau) << "\n"
      << "  ba_weight_scale: " << exact_number(o.ba.weight_scale) << "\n"
      << "  ba_min_disp: " << exact_number(o.ba.min_disp) << "\n"
      << "  fixed_poses: " << o.ba.fixed_poses << "\n"
      << "  ba_implementation: " << ba::implementation_name(o.ba.implementation) << "\n";
  return out.str();
}

}  // namespace fslam::io
