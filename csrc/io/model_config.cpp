#include "fslam/io/model_config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>

#include "fslam/util/check.h"

namespace fslam::io {
namespace {

// The section as one struct, for its defaults document and for writing a model's section.
struct ModelSection {
  net::HybridFlowNetOptions network;
  std::filesystem::path prior_weights;
};

const util::OptionTable<ModelSection>& model_section_table() {
  static const util::OptionTable<ModelSection> table = [] {
    util::OptionTable<ModelSection> t;
    add_model_section(t, &ModelSection::network, &ModelSection::prior_weights);
    return t;
  }();
  return table;
}

// The model section of a file written before the keys were field paths (`ba_steps: 2`), with the current keys
// (`ba: {steps: 2}`); current keys and anything else are kept as they are, for Config to check.
YAML::Node with_current_keys(const YAML::Node& section) {
  if (!section.IsMap()) return section;
  YAML::Node current(YAML::NodeType::Map);
  for (const auto& entry : section) {
    const auto rename = std::find_if(
        model_renamed_keys().begin(), model_renamed_keys().end(),
        [&](const RenamedKey& r) { return entry.first.IsScalar() && r.old_key == "model." + entry.first.Scalar(); });
    if (rename == model_renamed_keys().end()) {
      current[entry.first] = entry.second;
      continue;
    }
    const std::string path = rename->new_key.substr(std::string("model.").size());
    YAML::Node node = current;
    size_t begin = 0;
    for (size_t dot = path.find('.'); dot != std::string::npos; begin = dot + 1, dot = path.find('.', begin)) {
      const std::string part = path.substr(begin, dot - begin);
      if (!node[part].IsMap()) node[part] = YAML::Node(YAML::NodeType::Map);
      node.reset(node[part]);  // rebinds; `node = node[part]` would assign into the map
    }
    node[path.substr(begin)] = entry.second;
  }
  return current;
}

}  // namespace

const char* const kPriorWeightsDoc = "training with foundationstereo: tools/convert_foundationstereo.py output";

const std::vector<RenamedKey>& model_renamed_keys() {
  static const std::vector<RenamedKey> renamed = {
      {"model.corr_radius", "model.corr.radius"},
      {"model.corr_levels", "model.corr.levels"},
      {"model.corr_scale", "model.corr.scale"},
      {"model.tau_edge", "model.reliability.tau_edge"},
      {"model.tau_node", "model.reliability.tau_node"},
      {"model.ba_steps", "model.ba.steps"},
      {"model.ba_ep", "model.ba.ep"},
      {"model.ba_lm", "model.ba.lm"},
      {"model.ba_eta_factor", "model.ba.eta_factor"},
      {"model.geometry", "model.ba.use_geometry"},
      {"model.geometry_tau", "model.ba.geometry_tau"},
      {"model.ba_weight_scale", "model.ba.weight_scale"},
      {"model.ba_min_disp", "model.ba.min_disp"},
      {"model.fixed_poses", "model.ba.fixed_poses"},
      {"model.ba_implementation", "model.ba.implementation"},
  };
  return renamed;
}

const std::string& model_config_defaults() {
  static const std::string text = model_section_table().yaml();
  return text;
}

net::HybridFlowNetOptions model_options_from_config(const Config& c) {
  net::HybridFlowNetOptions o = net::hybrid_flow_net_options_table().read(c, "model");
  try {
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
  Config config(model_config_defaults(), "defaults of the model section");
  if (root.IsMap() && root["model"].IsDefined()) {
    YAML::Node section;
    section["model"] = with_current_keys(root["model"]);
    YAML::Emitter out;
    out << section;
    config.merge_yaml(out.c_str(), origin);
  }
  return model_options_from_config(config);
}

std::string model_config_yaml(const net::HybridFlowNetOptions& options) {
  return model_section_table().yaml(ModelSection{options, {}});
}

}  // namespace fslam::io
