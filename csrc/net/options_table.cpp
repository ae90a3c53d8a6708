#include "fslam/net/options_table.h"

#include "fslam/ba/options_table.h"
#include "fslam/corr/options_table.h"

namespace fslam::net {

const util::OptionTable<HybridFlowNetOptions>& hybrid_flow_net_options_table() {
  using Options = HybridFlowNetOptions;
  static const util::OptionTable<Options> table = [] {
    using util::at_least;
    using util::greater_than;
    using util::in_range;
    util::OptionTable<Options> t;
    t.add_enum("prior", &Options::prior,
               {{"none", PriorKind::kNone}, {"foundationstereo", PriorKind::kFoundationStereo}},
               "the geometric prior of the descriptor and context")
        .add_table("corr", &Options::corr, corr::corr_options_table())
        .add("motion_clamp", &Options::motion_clamp, "motion features clamped to +-this (grid px)", greater_than(0.0))
        .add("fusion_blocks", &Options::fusion_blocks, "residual blocks of the descriptor fusion",
             in_range<int64_t>(0, kMaxFusionBlocks))
        .add("gradient_gate", &Options::gradient_gate,
             "training: the update heads' gradient entries above this are zeroed (DROID-SLAM; 0 = off)", at_least(0.0))
        .add_table("reliability", &Options::reliability, ba::reliability_options_table())
        // motion_only and reset_disp_above are the call sites' (the filler's BA, the training rule).
        .add_table("ba", &Options::ba, ba::ba_options_table(),
                   {"steps", "ep", "lm", "eta_factor", "fixed_poses", "use_geometry", "geometry_tau", "weight_scale",
                    "min_disp", "implementation"});
    return t;
  }();
  return table;
}

// The table holds the BA keys a model sets; ba.check() holds the call sites' too.
void HybridFlowNetOptions::check() const {
  hybrid_flow_net_options_table().check(*this);
  ba.check();
}

}  // namespace fslam::net
