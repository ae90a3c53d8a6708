// Reliability masks from the BA residuals (the paper's §"Reliability-aware Flow Refinement"; DESIGN.md §7).
//
//   M_edge(u) = [‖r_flow(u)‖₁ < τ_edge]           (the paper's L_flow, an L1 norm; 0 where the projection is invalid)
//   M_node(u) = [mean over the valid edges e with ii[e] = i of ‖u_i − u_i^back‖₂ < τ_node]  (un-gated; 0 when no
//               edge leaving i is valid at u)
//   M = M_edge · M_node[ii]
// Computed at the given state (after the BA steps); the masks carry no gradient. The caller sets M = 1 where no
// residual exists yet (first iteration, new edges).
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

namespace fslam::ba {

struct ReliabilityOptions {
  // Flow residual threshold in grid pixels (the paper: 5). > 0.
  double tau_edge = 5.0;
  // Mean geometry residual threshold in grid pixels (the paper: 5). > 0.
  double tau_node = 5.0;
  void check() const;
};

struct ReliabilityMasks {
  at::Tensor edge;                    // [B, E, h, w] float 0/1, dtype of disps
  at::Tensor node;                    // [B, N, h, w] float 0/1
  at::Tensor mask;                    // [B, E, h, w] edge · node[ii]
  at::Tensor flow_residual_norm;      // [B, E, h, w] ‖r_flow‖₁ (0 where invalid)
  at::Tensor mean_geometry_residual;  // [B, N, h, w] mean un-gated ‖r_geo‖ over valid edges (0 where none)
};

// Shapes as BaProblem (bundle_adjustment.h).
ReliabilityMasks reliability_masks(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                   const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target,
                                   const ReliabilityOptions& options = {});

}  // namespace fslam::ba
