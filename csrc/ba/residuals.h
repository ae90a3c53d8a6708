// Residuals of the Bi-Consistent BA and their Jacobians (DESIGN.md §4 ba/, §7; docs/bi_ba.md).
//
// Every residual is written r = target − prediction, and the Jacobians are those of the *prediction* (J = ∂pred),
// so that the Gauss–Newton normal equations read (JᵀWJ)·Δ = JᵀW·r and the update is +Δ (poses by the left
// retraction T ← Exp(ξ)·T). Shapes: B batch, N frames, E edges (ii[e] → jj[e]), h×w the SLAM grid.
//
// Flow consistency (per edge and pixel u_i of frame i):
//   u_j = π(T_ji·π⁻¹(u_i, d_i)),   r_flow = target_ij − u_j                                  (2 components)
// Geometry consistency:
//   s = D_j(u_j) (bilinear sample of frame j's inverse depth), Y = T_ij·π⁻¹(u_j, s), u_back = π_i(Y),
//   r_geo = u_i − u_back                                                                     (2 components)
// Its Jacobians with respect to ξ_i, ξ_j and d_i hold frame j's inverse-depth map D_j fixed as a map: through
// Y's direct dependence on T_ij and through u_j, including the spatial slope ∇D_j(u_j) of the bilinear sample:
//   ∂u_back/∂ξ_i = A·[s·I, −hat(Y)] + A·G·∂u_j/∂ξ_i
//   ∂u_back/∂ξ_j = −A·[s·I, −hat(Y)]·Adj(T_ij) + A·G·∂u_j/∂ξ_j
//   ∂u_back/∂d_i = A·G·∂u_j/∂d_i
// with A = ∂π_i/∂Y (2×3) and G = ∂Y/∂u_j = R_ij·[[1/fx_j, 0], [0, 1/fy_j], [0, 0]] + t_ij·∇D_j(u_j)ᵀ (3×2).
// The dependence on frame j's grid values is ∂u_back/∂D_j(c_k) = b_k·∂u_back/∂s with ∂u_back/∂s = A·t_ij and b_k
// the bilinear weights of the four corners c_k of u_j: the normal equations keep it in the gradient and in the
// diagonal of the depth block (system_assembly.h), so that their fixed point is a stationary point of the
// objective.
#pragma once

#include <ATen/core/Tensor.h>

#include "fslam/ba/options.h"

namespace fslam::ba {

// One residual family on every (edge, pixel).
struct ResidualTerms {
  at::Tensor residual;       // [B, E, h, w, 2] target − prediction, grid pixels
  at::Tensor prediction;     // [B, E, h, w, 2] the predicted pixel (u_j for flow, u_back for geometry)
  at::Tensor valid;          // [B, E, h, w] bool: projections valid (DESIGN.md §3) and values finite
  at::Tensor jac_pose_i;     // [B, E, h, w, 2, 6] ∂prediction/∂ξ_i
  at::Tensor jac_pose_j;     // [B, E, h, w, 2, 6] ∂prediction/∂ξ_j
  at::Tensor jac_disp;       // [B, E, h, w, 2]    ∂prediction/∂d_i
  at::Tensor sampled_disp;   // geometry only: [B, E, h, w] s = D_j(u_j)
  at::Tensor sampled_slope;  // geometry only: [B, E, h, w, 2] ∇D_j(u_j)
  at::Tensor jac_sample;     // geometry only: [B, E, h, w, 2] ∂prediction/∂s (the map's values at u_j)
  at::Tensor corner_index;   // geometry only: [B, E, h, w, 4] int64 row-major pixels c_k of frame j around u_j
  at::Tensor corner_weight;  // geometry only: [B, E, h, w, 4] bilinear weights b_k (0 for corners outside)
};

// Flow residual against target [B, E, h, w, 2] (pixel coordinates in frame j, u_i + F_ij). poses [B, N, 7]
// world→camera, disps [B, N, h, w], intrinsics [B, N, 4] on the grid, ii/jj int64 [E] with ii != jj. Valid where
// the point is in front of camera j (Z > kMinDepth) and everything is finite, also when u_j leaves the image: as
// DROID-SLAM's BA (src/droid_kernels.cu projective_transform_kernel), the correlation lookup then returns zeros
// and the network's confidence decides.
ResidualTerms flow_residual(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                            const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target);

// Geometry residual (un-gated). `sampled_disps` [B, N, h, w], when defined, is the map D sampled for D_j
// (default: disps; tests pass the unperturbed maps to hold D_j fixed, as the linearisation does). Valid where the
// forward projection is valid, the back-projected point Y is in front of camera i (Y_z > kMinDepth) and
// everything is finite.
ResidualTerms geometry_residual(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                const at::Tensor& ii, const at::Tensor& jj,
                                const at::Tensor& sampled_disps = at::Tensor());

// Bilinear sample of images [B, E, h, w] at coords [B, E, h, w, 2] (pixel centres at integers, zero outside);
// differentiable in both arguments.
at::Tensor bilinear_sample(const at::Tensor& images, const at::Tensor& coords);
// The same sample, its spatial slope (∂/∂x, ∂/∂y) [B, E, h', w', 2] within the bilinear cell, and its four
// corners (x0, y0), (x0+1, y0), (x0, y0+1), (x0+1, y0+1) as row-major pixel indices (clamped into the image)
// [B, E, h', w', 4] with their weights (0 outside the image), so that value = Σ_k weight_k·image[index_k].
struct BilinearSample {
  at::Tensor value;
  at::Tensor slope;
  at::Tensor corner_index;
  at::Tensor corner_weight;
};
BilinearSample bilinear_sample_with_slope(const at::Tensor& images, const at::Tensor& coords);

// Everything one Gauss–Newton step needs, both residual families stacked along R (2 flow rows, then 2 geometry
// rows when options.use_geometry). Weights already include weight_scale, validity and the geometry gate; invalid
// or non-finite rows have weight 0 and residual 0.
struct Linearization {
  at::Tensor residual;    // [B, E, h·w, R]
  at::Tensor weight;      // [B, E, h·w, R]
  at::Tensor jac_pose_i;  // [B, E, h·w, R, 6]
  at::Tensor jac_pose_j;  // [B, E, h·w, R, 6]
  at::Tensor jac_disp;    // [B, E, h·w, R]
  at::Tensor flow_valid;  // [B, E, h, w] bool
  // [B, E, h, w] bool: valid, ‖r_geo‖ < τ, and D_j supported at u_j (all four bilinear corners of u_j in frame j
  // have a valid flow row with ω > 0 on some edge leaving j); undefined without geometry.
  at::Tensor geometry_active;
  // The geometry rows' dependence on frame jj[e]'s depths (undefined without geometry): ∂prediction/∂s of rows
  // R−2, R−1 [B, E, h·w, 2] and the corners of s = Σ_k b_k·D_j(c_k) [B, E, h·w, 4] (index int64, weight b_k);
  // all 0 where the geometry row is inactive.
  at::Tensor jac_sample;
  at::Tensor corner_index;
  at::Tensor corner_weight;
};

// weight: ω [B, E, h, w, 2] in [0, 1] (non-finite entries count as 0).
Linearization linearize(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                        const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target, const at::Tensor& weight,
                        const BaOptions& options);

// The same linearisation computed by our kernels (fused_pixel.h: float64 arithmetic; CPU loops parallel over edges, or
// CUDA): the inference path of Implementation::kFused on a GPU. On the CPU bundle_adjust assembles the same rows
// without storing them (fused_direct.h), and this is its reference. No autograd.
Linearization linearize_fused(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                              const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target,
                              const at::Tensor& weight, const BaOptions& options);

}  // namespace fslam::ba
