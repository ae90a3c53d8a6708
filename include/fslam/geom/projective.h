// Pinhole projective geometry on the SLAM grid with inverse depth (DESIGN.md §3).
//
// A pixel u = (x, y) of frame i (pixel centres at integer coordinates) with inverse depth d back-projects to the
// homogeneous point P = π⁻¹(u, d) = ((x − cx)/fx, (y − cy)/fy, 1, d), the point at depth 1/d scaled by d. For an
// edge (i, j) with world→camera poses T_i, T_j, the point in camera j is X = T_ji·P with T_ji = T_j·T_i⁻¹
//, and it projects to u_j = π(X) = (fx·X/Z + cx, fy·Y/Z + cy). Z is the depth ratio
// between the two views; the projection is valid when Z > kMinDepth (as DROID-SLAM) and u_j lies inside the
// target image ([0, w−1] × [0, h−1]).
//
// Jacobians (for bundle adjustment) of u_j with poses updated by left perturbation T ← Exp(ξ)·T, ξ = (τ, φ):
//   ∂u_j/∂X = [[fx/Z, 0, −fx·X/Z²], [0, fy/Z, −fy·Y/Z²]]              (2×3)
//   ∂u_j/∂ξ_j = ∂u_j/∂X · [d·I₃, −hat(X)]                               (2×6)
//   ∂u_j/∂ξ_i = −∂u_j/∂ξ_j · Adj(T_ji)                                   (2×6)
//   ∂u_j/∂d_i = ∂u_j/∂X · t_ji                                           (2×1)
// (the last column of T_ji multiplies d; X's homogeneous coordinate stays d).
#pragma once

#include <ATen/core/Tensor.h>

namespace fslam::geom {

// Homogeneous depth below which a transformed point counts as behind (or too close to) the camera.
inline constexpr double kMinDepth = 0.2;

// π⁻¹: inverse depths [..., h, w] and intrinsics [..., 4] (fx, fy, cx, cy) → homogeneous points [..., h, w, 4].
at::Tensor iproj(const at::Tensor& disps, const at::Tensor& intrinsics);

// π: points [..., 3] or [..., 4] (only X, Y, Z are used) with intrinsics broadcastable to [..., 4] → pixels
// [..., 2]. Z is clamped away from 0 (|Z| ≥ 1e-6 with its sign) so the result is finite; use the validity mask.
at::Tensor proj(const at::Tensor& points, const at::Tensor& intrinsics);

// Pixel grid (x, y) of an h×w image, [h, w, 2].
at::Tensor pixel_grid(int64_t h, int64_t w, const at::TensorOptions& options);

// The projection of every pixel of frame ii[e] into frame jj[e].
struct EdgeProjection {
  at::Tensor coords;      // [B, E, h, w, 2] pixels in frame j
  at::Tensor points;      // [B, E, h, w, 4] X = T_ji·π⁻¹(u_i, d_i) in camera j
  at::Tensor in_front;    // [B, E, h, w] bool: Z > kMinDepth
  at::Tensor inside;      // [B, E, h, w] bool: coords within [0, w−1] × [0, h−1]
  at::Tensor valid;       // [B, E, h, w] bool: in_front && inside
  at::Tensor jac_pose_i;  // [B, E, h, w, 2, 6] ∂u_j/∂ξ_i (only when requested)
  at::Tensor jac_pose_j;  // [B, E, h, w, 2, 6] ∂u_j/∂ξ_j
  at::Tensor jac_disp;    // [B, E, h, w, 2]    ∂u_j/∂d_i
};

// poses [B, N, 7] world→camera, disps [B, N, h, w], intrinsics [B, N, 4], ii/jj int64 [E] with ii != jj.
EdgeProjection project_edges(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                             const at::Tensor& ii, const at::Tensor& jj, bool with_jacobians);

// Flow induced by poses and depths: coords_j − u_i, [B, E, h, w, 2], with the validity mask [B, E, h, w] bool.
struct InducedFlow {
  at::Tensor flow;
  at::Tensor valid;
};
InducedFlow induced_flow(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                         const at::Tensor& ii, const at::Tensor& jj);

}  // namespace fslam::geom
