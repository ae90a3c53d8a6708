#include "fslam/ba/options.h"

#include "fslam/ba/options_table.h"
#include "fslam/util/check.h"

namespace fslam::ba {

const util::OptionTable<BaOptions>& ba_options_table() {
  static const util::OptionTable<BaOptions> table = [] {
    using util::at_least;
    using util::greater_than;
    util::OptionTable<BaOptions> t;
    t.add("steps", &BaOptions::steps, "Gauss-Newton / LM steps per call", at_least(1))
        .add("ep", &BaOptions::ep, "constant damping of the reduced camera system", at_least(0.0))
        .add("lm", &BaOptions::lm, "relative damping of the reduced camera system", at_least(0.0))
        .add("eta_factor", &BaOptions::eta_factor, "factor on the network's depth damping eta", at_least(0.0))
        .add("fixed_poses", &BaOptions::fixed_poses, "the first poses held fixed (gauge)", at_least(0))
        .add("motion_only", &BaOptions::motion_only, "poses only: inverse depths are constants")
        .add("use_geometry", &BaOptions::use_geometry, "Bi-Consistent BA (false: flow-only, as DROID-SLAM)")
        .add("geometry_tau", &BaOptions::geometry_tau, "geometry residual gate (grid px)", greater_than(0.0))
        .add("weight_scale", &BaOptions::weight_scale, "scale of both residuals' weights", greater_than(0.0))
        .add("min_disp", &BaOptions::min_disp, "inverse depths clamped to at least this", at_least(0.0))
        .add("reset_disp_above", &BaOptions::reset_disp_above,
             "inverse depths above this restart at 0 (0: off; training)", at_least(0.0))
        .add_enum("implementation", &BaOptions::implementation,
                  {{"torch", Implementation::kTorch}, {"fused", Implementation::kFused}},
                  "torch (differentiable) | fused (inference kernels)");
    return t;
  }();
  return table;
}

void BaOptions::check() const {
  ba_options_table().check(*this);
}

Implementation parse_implementation(const std::string& name) {
  if (name == "torch") return Implementation::kTorch;
  if (name == "fused") return Implementation::kFused;
  throw Error("unknown BA implementation '" + name + "' (expected torch or fused)");
}

std::string implementation_name(Implementation implementation) {
  return implementation == Implementation::kTorch ? "torch" : "fused";
}

}  // namespace fslam::ba
