#include "residuals.h"

#include <ATen/ATen.h>

#include <vector>

#include "fslam/geom/projective.h"
#include "fslam/geom/se3.h"
#include "fslam/geom/so3.h"
#include "fslam/util/check.h"

namespace fslam::ba {
namespace {

// ∂π/∂X for points [..., ≥3] and intrinsics [..., 4] broadcastable: [..., 2, 3].
at::Tensor projection_jacobian(const at::Tensor& points, const at::Tensor& k) {
  const at::Tensor x = points.select(-1, 0), y = points.select(-1, 1), z = points.select(-1, 2);
  const at::Tensor z_safe = at::where(z.abs() < 1e-6, at::full_like(z, 1e-6), z);
  const at::Tensor inv_z = 1.0 / z_safe;
  const at::Tensor fx = k.select(-1, 0), fy = k.select(-1, 1);
  const at::Tensor zero = at::zeros_like(x);
  return at::stack({(fx * inv_z).expand_as(x), zero, -fx * x * inv_z * inv_z, zero, (fy * inv_z).expand_as(x),
                    -fy * y * inv_z * inv_z},
                   -1)
      .unflatten(-1, {2, 3});
}

void check_edge_field(const at::Tensor& t, const char* name, const at::Tensor& disps, int64_t edges, int64_t last) {
  FSLAM_CHECK(t.defined(), name, " is undefined");
  FSLAM_CHECK(t.dim() == 5 && t.size(0) == disps.size(0) && t.size(1) == edges && t.size(2) == disps.size(2) &&
                  t.size(3) == disps.size(3) && t.size(4) == last,
              name, " must be [B, E, h, w, ", last, "] = [", disps.size(0), ", ", edges, ", ", disps.size(2), ", ",
              disps.size(3), ", ", last, "], got ", t.sizes());
  FSLAM_CHECK(t.scalar_type() == disps.scalar_type(), name, " must have the dtype of disps (", disps.scalar_type(),
              "), got ", t.scalar_type());
  FSLAM_CHECK(t.device() == disps.device(), name, " must be on the device of disps");
}

at::Tensor finite_rows(const at::Tensor& t) {
  return at::isfinite(t).all(-1);
}

}  // namespace

BilinearSample bilinear_sample_with_slope(const at::Tensor& images, const at::Tensor& coords) {
  FSLAM_CHECK(images.dim() == 4, "images must be [B, E, h, w], got ", images.sizes());
  FSLAM_CHECK(
      coords.dim() == 5 && coords.size(0) == images.size(0) && coords.size(1) == images.size(1) && coords.size(4) == 2,
      "coords must be [B, E, h', w', 2] matching images ", images.sizes(), ", got ", coords.sizes());
  const int64_t h = images.size(2), w = images.size(3);
  // Non-finite coordinates sample 0 (and are invalid for the caller anyway).
  const at::Tensor safe = at::where(at::isfinite(coords), coords, at::full_like(coords, -10.0));
  const at::Tensor x = safe.select(-1, 0), y = safe.select(-1, 1);
  const at::Tensor x0 = at::floor(x).detach(), y0 = at::floor(y).detach();
  const at::Tensor wx = x - x0, wy = y - y0;
  const at::Tensor flat = images.flatten(2);  // [B, E, h·w]
  std::vector<at::Tensor> indices, insides;
  auto corner = [&](const at::Tensor& cx, const at::Tensor& cy) {
    const at::Tensor inside = (cx >= 0) & (cx <= w - 1) & (cy >= 0) & (cy <= h - 1);
    const at::Tensor index = (cy.clamp(0, h - 1) * w + cx.clamp(0, w - 1)).to(at::kLong);
    indices.push_back(index);
    insides.push_back(inside);
    const at::Tensor value = at::gather(flat, 2, index.flatten(2)).view(index.sizes());
    return at::where(inside, value, at::zeros_like(value));
  };
  const at::Tensor v00 = corner(x0, y0), v10 = corner(x0 + 1, y0), v01 = corner(x0, y0 + 1);
  const at::Tensor v11 = corner(x0 + 1, y0 + 1);
  const at::Tensor weights[4] = {(1 - wx) * (1 - wy), wx * (1 - wy), (1 - wx) * wy, wx * wy};
  BilinearSample out;
  out.value = v00 * weights[0] + v10 * weights[1] + v01 * weights[2] + v11 * weights[3];
  out.slope = at::stack({(1 - wy) * (v10 - v00) + wy * (v11 - v01), (1 - wx) * (v01 - v00) + wx * (v11 - v10)}, -1);
  out.corner_index = at::stack(indices, -1);
  std::vector<at::Tensor> masked;
  for (int k = 0; k < 4; ++k) masked.push_back(at::where(insides[k], weights[k], at::zeros_like(weights[k])));
  out.corner_weight = at::stack(masked, -1);
  return out;
}

at::Tensor bilinear_sample(const at::Tensor& images, const at::Tensor& coords) {
  return bilinear_sample_with_slope(images, coords).value;
}

ResidualTerms flow_residual(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                            const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target) {
  geom::EdgeProjection projection = geom::project_edges(poses, disps, intrinsics, ii, jj, true);
  check_edge_field(target, "target", disps, ii.size(0), 2);
  ResidualTerms out;
  out.prediction = projection.coords;
  out.residual = target - projection.coords;
  out.valid = projection.in_front & finite_rows(projection.coords) & finite_rows(target);
  out.jac_pose_i = projection.jac_pose_i;
  out.jac_pose_j = projection.jac_pose_j;
  out.jac_disp = projection.jac_disp;
  return out;
}

ResidualTerms geometry_residual(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& sampled_disps) {
  geom::EdgeProjection projection = geom::project_edges(poses, disps, intrinsics, ii, jj, true);
  const at::Tensor ii_d = ii.to(poses.device()), jj_d = jj.to(poses.device());
  const at::Tensor coords_j = projection.coords;
  const at::Tensor source = sampled_disps.defined() ? sampled_disps : disps;
  FSLAM_CHECK(source.sizes() == disps.sizes(), "sampled_disps must be [B, N, h, w] = ", disps.sizes(), ", got ",
              source.sizes());
  const BilinearSample sample = bilinear_sample_with_slope(source.index_select(1, jj_d), coords_j);
  const at::Tensor& s = sample.value;
  const at::Tensor k_i = intrinsics.index_select(1, ii_d).unsqueeze(2).unsqueeze(2);  // [B, E, 1, 1, 4]
  const at::Tensor k_j = intrinsics.index_select(1, jj_d).unsqueeze(2).unsqueeze(2);
  // Q = π⁻¹(u_j, s) and Y = T_ij·Q in camera i.
  const at::Tensor qx = (coords_j.select(-1, 0) - k_j.select(-1, 2)) / k_j.select(-1, 0);
  const at::Tensor qy = (coords_j.select(-1, 1) - k_j.select(-1, 3)) / k_j.select(-1, 1);
  const at::Tensor q = at::stack({qx, qy, at::ones_like(qx), s}, -1);
  const at::Tensor pose_ij = geom::se3::mul(poses.index_select(1, ii_d), geom::se3::inv(poses.index_select(1, jj_d)));
  const at::Tensor pose_px = pose_ij.unsqueeze(2).unsqueeze(2);  // [B, E, 1, 1, 7]
  const at::Tensor y = geom::se3::act(pose_px, q);
  const at::Tensor u_back = geom::proj(y, k_i);
  const at::Tensor grid = geom::pixel_grid(disps.size(2), disps.size(3), disps.options());

  ResidualTerms out;
  out.sampled_disp = s;
  out.sampled_slope = sample.slope;
  out.prediction = u_back;
  out.residual = grid - u_back;
  out.valid = projection.valid & (y.select(-1, 2) > geom::kMinDepth) & finite_rows(u_back) & at::isfinite(s);

  // A = ∂π_i/∂Y, B = ∂Y/∂ξ_i (direct) = [s·I, −hat(Y)], G = ∂Y/∂u_j.
  const at::Tensor a = projection_jacobian(y, k_i);
  const at::Tensor eye = at::eye(3, y.options());
  const at::Tensor dy_dxi = at::cat({s.unsqueeze(-1).unsqueeze(-1) * eye, -geom::so3::hat(y.narrow(-1, 0, 3))}, -1);
  const at::Tensor ab = at::matmul(a, dy_dxi);                                                 // [.., 2, 6]
  const at::Tensor r_ij = geom::so3::matrix(pose_px.narrow(-1, 3, 4));                         // [B, E, 1, 1, 3, 3]
  const at::Tensor inv_f = at::stack({1.0 / k_j.select(-1, 0), 1.0 / k_j.select(-1, 1)}, -1);  // [B, E, 1, 1, 2]
  const at::Tensor g = r_ij.narrow(-1, 0, 2) * inv_f.unsqueeze(-2);                            // [.., 3, 2]
  // The sample follows u_j along D_j's bilinear slope: ∂Y/∂u_j += t_ij·∇D_j(u_j)ᵀ.
  const at::Tensor t_ij = pose_px.narrow(-1, 0, 3);                               // [B, E, 1, 1, 3]
  const at::Tensor g_full = g + t_ij.unsqueeze(-1) * sample.slope.unsqueeze(-2);  // [.., 3, 2]
  const at::Tensor ag = at::matmul(a, g_full);                                    // [.., 2, 2]
  out.jac_pose_i = ab + at::matmul(ag, projection.jac_pose_i);
  out.jac_pose_j = -at::matmul(ab, geom::se3::adj_matrix(pose_px)) + at::matmul(ag, projection.jac_pose_j);
  out.jac_disp = at::matmul(ag, projection.jac_disp.unsqueeze(-1)).squeeze(-1);
  // ∂Y/∂s = t_ij.
  out.jac_sample = at::matmul(a, t_ij.unsqueeze(-1)).squeeze(-1);
  out.corner_index = sample.corner_index;
  out.corner_weight = sample.corner_weight;
  return out;
}

Linearization linearize(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                        const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target, const at::Tensor& weight,
                        const BaOptions& options) {
  options.check();
  const int64_t b = disps.size(0), e = ii.size(0), hw = disps.size(2) * disps.size(3);
  check_edge_field(weight, "weight", disps, e, 2);
  const ResidualTerms flow = flow_residual(poses, disps, intrinsics, ii, jj, target);
  // ω with non-finite entries as 0.
  const at::Tensor omega = at::where(at::isfinite(weight), weight, at::zeros_like(weight));
  const at::Tensor flow_rows = flow.valid.unsqueeze(-1).expand_as(omega);

  std::vector<at::Tensor> residuals, weights, jac_i, jac_j, jac_d;
  auto add = [&](const ResidualTerms& terms, const at::Tensor& rows, const at::Tensor& w) {
    const at::Tensor zero = at::zeros({}, w.options());
    residuals.push_back(at::where(rows, terms.residual, zero));
    weights.push_back(at::where(rows, w, zero));
    const at::Tensor rows6 = rows.unsqueeze(-1);
    jac_i.push_back(at::where(rows6, terms.jac_pose_i, zero));
    jac_j.push_back(at::where(rows6, terms.jac_pose_j, zero));
    jac_d.push_back(at::where(rows, terms.jac_disp, zero));
  };
  add(flow, flow_rows, options.weight_scale * omega);

  Linearization out;
  out.flow_valid = flow.valid;
  if (options.use_geometry) {
    const ResidualTerms geo = geometry_residual(poses, disps, intrinsics, ii, jj);
    // The gate is a set membership, not differentiated.
    const at::Tensor gate = geo.residual.detach().pow(2).sum(-1) < options.geometry_tau * options.geometry_tau;
    // D_j(u_j) counts only where frame j's depths around u_j are themselves constrained at this linearisation
    // point (every bilinear corner has a valid flow row with ω > 0 on some edge leaving j): otherwise the term
    // would pull d_i towards depths that nothing constrains (e.g. pixels that left the field of view).
    at::Tensor supported;
    {
      at::NoGradGuard no_grad;
      const at::Tensor rows = (flow.valid & (omega.sum(-1) > 0)).to(disps.scalar_type());
      const at::Tensor ii_d = ii.to(disps.device()), jj_d = jj.to(disps.device());
      const at::Tensor support = (at::zeros_like(disps).index_add(1, ii_d, rows) > 0).to(disps.scalar_type());
      supported = bilinear_sample(support.index_select(1, jj_d), flow.prediction.detach()) > 1.0 - 1e-6;
    }
    out.geometry_active = geo.valid & gate & supported;
    const at::Tensor w_geo = (options.weight_scale * (1.0 - omega.mean(-1))).clamp_min(0.0);
    add(geo, out.geometry_active.unsqueeze(-1).expand_as(omega), w_geo.unsqueeze(-1).expand_as(omega));
    const at::Tensor active = out.geometry_active.unsqueeze(-1);
    const at::Tensor zero = at::zeros({}, disps.options());
    out.jac_sample = at::where(active, geo.jac_sample, zero).reshape({b, e, hw, 2});
    out.corner_index =
        at::where(active, geo.corner_index, at::zeros({}, geo.corner_index.options())).reshape({b, e, hw, 4});
    out.corner_weight = at::where(active, geo.corner_weight, zero).reshape({b, e, hw, 4});
  }
  const int64_t rows = static_cast<int64_t>(residuals.size()) * 2;
  out.residual = at::cat(residuals, -1).reshape({b, e, hw, rows});
  out.weight = at::cat(weights, -1).reshape({b, e, hw, rows});
  out.jac_pose_i = at::cat(jac_i, -2).reshape({b, e, hw, rows, 6});
  out.jac_pose_j = at::cat(jac_j, -2).reshape({b, e, hw, rows, 6});
  out.jac_disp = at::cat(jac_d, -1).reshape({b, e, hw, rows});
  return out;
}

}  // namespace fslam::ba
