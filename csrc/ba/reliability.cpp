#include "fslam/ba/reliability.h"

#include <ATen/ATen.h>

#include <cmath>

#include "fslam/ba/options_table.h"
#include "fslam/util/check.h"
#include "residuals.h"

namespace fslam::ba {

const util::OptionTable<ReliabilityOptions>& reliability_options_table() {
  static const util::OptionTable<ReliabilityOptions> table = [] {
    util::OptionTable<ReliabilityOptions> t;
    t.add("tau_edge", &ReliabilityOptions::tau_edge, "edge reliability threshold (grid px)", util::greater_than(0.0))
        .add("tau_node", &ReliabilityOptions::tau_node, "node reliability threshold (grid px)",
             util::greater_than(0.0));
    return t;
  }();
  return table;
}

void ReliabilityOptions::check() const {
  reliability_options_table().check(*this, "reliability");
}

ReliabilityMasks reliability_masks(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                   const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target,
                                   const ReliabilityOptions& options) {
  options.check();
  at::NoGradGuard no_grad;
  const at::Tensor p = poses.detach(), d = disps.detach(), k = intrinsics.detach(), t = target.detach();
  const ResidualTerms flow = flow_residual(p, d, k, ii, jj, t);
  const ResidualTerms geo = geometry_residual(p, d, k, ii, jj);
  const at::Tensor zero = at::zeros({}, d.options());
  ReliabilityMasks out;
  // L1, as the paper's L_flow = ‖u_proj − (u_i + F_i→j)‖₁ that M_edge thresholds; the node term stays L2.
  out.flow_residual_norm = at::where(flow.valid, flow.residual.abs().sum(-1), zero);
  out.edge = (flow.valid & (out.flow_residual_norm < options.tau_edge)).to(d.scalar_type());

  const at::Tensor geo_norm = at::where(geo.valid, geo.residual.norm(2, -1), zero);
  const at::Tensor ii_d = ii.to(d.device());
  const at::Tensor sum = at::zeros_like(d).index_add(1, ii_d, geo_norm);
  const at::Tensor count = at::zeros_like(d).index_add(1, ii_d, geo.valid.to(d.scalar_type()));
  out.mean_geometry_residual = at::where(count > 0, sum / count.clamp_min(1.0), zero);
  out.node = ((count > 0) & (out.mean_geometry_residual < options.tau_node)).to(d.scalar_type());
  out.mask = out.edge * out.node.index_select(1, ii_d);
  return out;
}

}  // namespace fslam::ba
