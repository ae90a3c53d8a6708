#include "fslam/geom/projective.h"

#include <ATen/ATen.h>

#include <string>

#include "fslam/device/value_check.h"
#include "fslam/geom/se3.h"
#include "fslam/geom/so3.h"
#include "fslam/util/check.h"

namespace fslam::geom {
namespace {

void check_graph_inputs(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                        const at::Tensor& ii, const at::Tensor& jj) {
  FSLAM_CHECK(poses.dim() == 3 && poses.size(2) == 7, "poses must be [B, N, 7], got ", poses.sizes());
  FSLAM_CHECK(disps.dim() == 4 && disps.size(0) == poses.size(0) && disps.size(1) == poses.size(1),
              "disps must be [B, N, h, w] with B, N of poses ", poses.sizes(), ", got ", disps.sizes());
  FSLAM_CHECK(intrinsics.dim() == 3 && intrinsics.size(0) == poses.size(0) && intrinsics.size(1) == poses.size(1) &&
                  intrinsics.size(2) == 4,
              "intrinsics must be [B, N, 4] with B, N of poses ", poses.sizes(), ", got ", intrinsics.sizes());
  FSLAM_CHECK(at::isFloatingType(poses.scalar_type()) && disps.scalar_type() == poses.scalar_type() &&
                  intrinsics.scalar_type() == poses.scalar_type(),
              "poses, disps and intrinsics must share one floating dtype");
  FSLAM_CHECK(ii.dim() == 1 && jj.dim() == 1 && ii.size(0) == jj.size(0), "ii and jj must be [E] with the same E, got ",
              ii.sizes(), " and ", jj.sizes());
  FSLAM_CHECK(ii.scalar_type() == at::kLong && jj.scalar_type() == at::kLong, "ii and jj must be int64");
  if (ii.numel() > 0) {
    const int64_t n = poses.size(1);
    device::check_values(((ii >= 0) & (ii < n) & (jj >= 0) & (jj < n)).all(),
                         "edge indices must lie in [0, " + std::to_string(n) + ")");
    device::check_values((ii != jj).all(), "an edge with ii == jj (a frame to itself) is not allowed");
  }
}

}  // namespace

at::Tensor pixel_grid(int64_t h, int64_t w, const at::TensorOptions& options) {
  const at::Tensor y = at::arange(h, options).view({h, 1}).expand({h, w});
  const at::Tensor x = at::arange(w, options).view({1, w}).expand({h, w});
  return at::stack({x, y}, -1);
}

at::Tensor iproj(const at::Tensor& disps, const at::Tensor& intrinsics) {
  FSLAM_CHECK(disps.dim() >= 2, "disps must be [..., h, w], got ", disps.sizes());
  FSLAM_CHECK(intrinsics.dim() >= 1 && intrinsics.size(-1) == 4, "intrinsics must be [..., 4], got ",
              intrinsics.sizes());
  const int64_t h = disps.size(-2), w = disps.size(-1);
  const at::Tensor grid = pixel_grid(h, w, disps.options());
  const at::Tensor k = intrinsics.unsqueeze(-2).unsqueeze(-2);  // [..., 1, 1, 4]
  const at::Tensor x = (grid.select(-1, 0) - k.select(-1, 2)) / k.select(-1, 0);
  const at::Tensor y = (grid.select(-1, 1) - k.select(-1, 3)) / k.select(-1, 1);
  const at::Tensor ones = at::ones_like(disps);
  return at::stack({x.expand_as(disps), y.expand_as(disps), ones, disps}, -1);
}

at::Tensor proj(const at::Tensor& points, const at::Tensor& intrinsics) {
  FSLAM_CHECK(points.dim() >= 1 && (points.size(-1) == 3 || points.size(-1) == 4), "points must be [..., 3|4], got ",
              points.sizes());
  FSLAM_CHECK(intrinsics.dim() >= 1 && intrinsics.size(-1) == 4, "intrinsics must be [..., 4], got ",
              intrinsics.sizes());
  const at::Tensor z = points.select(-1, 2);
  const at::Tensor z_safe =
      at::where(z.abs() < 1e-6, at::where(z < 0, -1e-6 * at::ones_like(z), 1e-6 * at::ones_like(z)), z);
  const at::Tensor u = intrinsics.select(-1, 0) * points.select(-1, 0) / z_safe + intrinsics.select(-1, 2);
  const at::Tensor v = intrinsics.select(-1, 1) * points.select(-1, 1) / z_safe + intrinsics.select(-1, 3);
  return at::stack({u, v}, -1);
}

EdgeProjection project_edges(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                             const at::Tensor& ii, const at::Tensor& jj, bool with_jacobians) {
  check_graph_inputs(poses, disps, intrinsics, ii, jj);
  const int64_t h = disps.size(2), w = disps.size(3);
  const at::Tensor ii_d = ii.to(poses.device()), jj_d = jj.to(poses.device());
  // T_ji = T_j · T_i⁻¹ per edge, broadcast over the pixels.
  const at::Tensor pose_ji = se3::mul(poses.index_select(1, jj_d), se3::inv(poses.index_select(1, ii_d)));
  const at::Tensor points_i = iproj(disps.index_select(1, ii_d), intrinsics.index_select(1, ii_d));
  const at::Tensor pose_px = pose_ji.unsqueeze(2).unsqueeze(2);  // [B, E, 1, 1, 7]
  EdgeProjection out;
  out.points = se3::act(pose_px, points_i);
  const at::Tensor k_j = intrinsics.index_select(1, jj_d).unsqueeze(2).unsqueeze(2);  // [B, E, 1, 1, 4]
  out.coords = proj(out.points, k_j);
  out.in_front = out.points.select(-1, 2) > kMinDepth;
  const at::Tensor x = out.coords.select(-1, 0), y = out.coords.select(-1, 1);
  out.inside = (x >= 0) & (x <= w - 1) & (y >= 0) & (y <= h - 1);
  out.valid = out.in_front & out.inside;
  if (!with_jacobians) return out;

  const at::Tensor X = out.points.select(-1, 0), Y = out.points.select(-1, 1);
  const at::Tensor Z = out.points.select(-1, 2), D = out.points.select(-1, 3);
  const at::Tensor z_safe = at::where(Z.abs() < 1e-6, 1e-6 * at::ones_like(Z), Z);
  const at::Tensor inv_z = 1.0 / z_safe;
  const at::Tensor fx = k_j.select(-1, 0), fy = k_j.select(-1, 1);
  const at::Tensor zero = at::zeros_like(X);
  // ∂u/∂X [.., 2, 3].
  const at::Tensor jac_proj =
      at::stack({fx * inv_z, zero, -fx * X * inv_z * inv_z, zero, fy * inv_z, -fy * Y * inv_z * inv_z}, -1)
          .unflatten(-1, {2, 3});
  // ∂X/∂ξ_j = [d·I, −hat(X)] [.., 3, 6].
  const at::Tensor xyz = out.points.narrow(-1, 0, 3);
  const at::Tensor eye = at::eye(3, X.options());
  const at::Tensor d_eye = D.unsqueeze(-1).unsqueeze(-1) * eye;
  const at::Tensor dX_dxi = at::cat({d_eye, -so3::hat(xyz)}, -1);
  out.jac_pose_j = at::matmul(jac_proj, dX_dxi);
  out.jac_pose_i = -at::matmul(out.jac_pose_j, se3::adj_matrix(pose_px));
  const at::Tensor t_ji = pose_px.narrow(-1, 0, 3).unsqueeze(-1);  // [B, E, 1, 1, 3, 1]
  out.jac_disp = at::matmul(jac_proj, t_ji).squeeze(-1);
  return out;
}

InducedFlow induced_flow(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                         const at::Tensor& ii, const at::Tensor& jj) {
  const EdgeProjection projection = project_edges(poses, disps, intrinsics, ii, jj, false);
  const at::Tensor grid = pixel_grid(disps.size(2), disps.size(3), disps.options());
  return {projection.coords - grid, projection.valid};
}

}  // namespace fslam::geom
