#include "fslam/geom/sim3.h"

#include <ATen/ATen.h>

#include "batch_ops.h"
#include "fslam/device/value_check.h"
#include "fslam/geom/so3.h"
#include "fslam/util/check.h"

namespace fslam::geom::sim3 {
namespace {

void check_transform(const at::Tensor& s, const char* name) {
  FSLAM_CHECK(s.defined() && s.dim() >= 1 && s.size(-1) == 8, name,
              " must be Sim(3) transforms [..., 8] (tx, ty, tz, qx, qy, qz, qw, s), got ",
              s.defined() ? s.sizes() : at::IntArrayRef{});
  FSLAM_CHECK(at::isFloatingType(s.scalar_type()), name, " must be a floating tensor");
}

void check_tangent(const at::Tensor& xi, const char* name) {
  FSLAM_CHECK(xi.defined() && xi.dim() >= 1 && xi.size(-1) == 7, name,
              " must be sim(3) vectors [..., 7] (τ, φ, σ), got ", xi.defined() ? xi.sizes() : at::IntArrayRef{});
  FSLAM_CHECK(at::isFloatingType(xi.scalar_type()), name, " must be a floating tensor");
}

at::Tensor translation(const at::Tensor& s) {
  return s.narrow(-1, 0, 3);
}
at::Tensor rotation(const at::Tensor& s) {
  return s.narrow(-1, 3, 4);
}
at::Tensor scale(const at::Tensor& s) {
  return s.narrow(-1, 7, 1);
}

// W(φ, σ) = ∫₀¹ exp(u·G) du with G = hat(φ) + σI: the top-right block of exp([[G, I], [0, 0]]).
at::Tensor w_matrix(const at::Tensor& phi, const at::Tensor& sigma) {
  const at::Tensor eye = at::eye(3, phi.options()).expand(so3::hat(phi).sizes());
  const at::Tensor g = so3::hat(phi) + sigma.unsqueeze(-1) * eye;
  const at::Tensor top = at::cat({g, eye}, -1);
  const at::Tensor block = at::cat({top, at::zeros_like(top)}, -2);
  return at::linalg_matrix_exp(block).narrow(-2, 0, 3).narrow(-1, 3, 3);
}

}  // namespace

at::Tensor identity(at::IntArrayRef batch_shape, const at::TensorOptions& options) {
  std::vector<int64_t> shape(batch_shape.begin(), batch_shape.end());
  shape.push_back(8);
  at::Tensor transform = at::zeros(shape, options);
  transform.select(-1, 6).fill_(1.0);
  transform.select(-1, 7).fill_(1.0);
  return transform;
}

at::Tensor exp(const at::Tensor& xi) {
  check_tangent(xi, "xi");
  const at::Tensor tau = xi.narrow(-1, 0, 3), phi = xi.narrow(-1, 3, 3), sigma = xi.narrow(-1, 6, 1);
  const at::Tensor t = at::matmul(w_matrix(phi, sigma), tau.unsqueeze(-1)).squeeze(-1);
  return at::cat({t, so3::exp(phi), at::exp(sigma)}, -1);
}

at::Tensor log(const at::Tensor& transform) {
  check_transform(transform, "transform");
  const at::Tensor phi = so3::log(rotation(transform));
  const at::Tensor sigma = at::log(scale(transform));
  const at::Tensor tau = at::linalg_solve(w_matrix(phi, sigma), translation(transform).unsqueeze(-1)).squeeze(-1);
  return at::cat({tau, phi, sigma}, -1);
}

at::Tensor inv(const at::Tensor& transform) {
  check_transform(transform, "transform");
  const at::Tensor q_inv = so3::quat_inv(rotation(transform));
  const at::Tensor s_inv = 1.0 / scale(transform);
  return at::cat({-s_inv * so3::rotate(q_inv, translation(transform)), q_inv, s_inv}, -1);
}

at::Tensor mul(const at::Tensor& a, const at::Tensor& b) {
  check_transform(a, "a");
  check_transform(b, "b");
  const auto [ab, bb] = detail::broadcast_batch(a, b);
  const at::Tensor t = scale(ab) * so3::rotate(rotation(ab), translation(bb)) + translation(ab);
  return at::cat({t, so3::quat_mul(rotation(ab), rotation(bb)), scale(ab) * scale(bb)}, -1);
}

at::Tensor act(const at::Tensor& transform, const at::Tensor& points) {
  check_transform(transform, "transform");
  FSLAM_CHECK(points.dim() >= 1 && (points.size(-1) == 3 || points.size(-1) == 4),
              "points must be [..., 3] or homogeneous [..., 4], got ", points.sizes());
  const at::Tensor q = rotation(transform), s = scale(transform), t = translation(transform);
  if (points.size(-1) == 3) return s * so3::rotate(q, points) + t;
  const at::Tensor w = points.narrow(-1, 3, 1);
  const at::Tensor xyz = s * so3::rotate(q, points.narrow(-1, 0, 3)) + t * w;
  return at::cat({xyz, w.expand_as(xyz.narrow(-1, 0, 1))}, -1);
}

at::Tensor adj_matrix(const at::Tensor& transform) {
  check_transform(transform, "transform");
  const at::Tensor r = so3::matrix(rotation(transform));
  const at::Tensor t = translation(transform);
  const at::Tensor s = scale(transform).unsqueeze(-1);
  const at::Tensor z33 = at::zeros_like(r);
  const at::Tensor z31 = at::zeros_like(t.unsqueeze(-1));
  const at::Tensor row_tau = at::cat({s * r, at::matmul(so3::hat(t), r), -t.unsqueeze(-1)}, -1);
  const at::Tensor row_phi = at::cat({z33, r, z31}, -1);
  at::Tensor row_sigma = at::zeros_like(row_phi.narrow(-2, 0, 1));
  row_sigma = row_sigma + at::tensor({0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0}, r.options());
  return at::cat({row_tau, row_phi, row_sigma}, -2);
}

at::Tensor adj(const at::Tensor& transform, const at::Tensor& xi) {
  check_transform(transform, "transform");
  check_tangent(xi, "xi");
  const at::Tensor q = rotation(transform);
  const at::Tensor r_tau = so3::rotate(q, xi.narrow(-1, 0, 3));
  const at::Tensor r_phi = so3::rotate(q, xi.narrow(-1, 3, 3));
  const at::Tensor sigma = xi.narrow(-1, 6, 1);
  const at::Tensor t = translation(transform).expand_as(r_phi);
  const at::Tensor s = scale(transform);
  return at::cat({s * r_tau + detail::cross3(t, r_phi) - t * sigma, r_phi, sigma.expand_as(r_phi.narrow(-1, 0, 1))},
                 -1);
}

at::Tensor adjT(const at::Tensor& transform, const at::Tensor& a) {
  check_transform(transform, "transform");
  check_tangent(a, "a");
  // Adj(S)ᵀ = [[sRᵀ, 0, 0], [−Rᵀ·hat(t), Rᵀ, 0], [−tᵀ, 0, 1]].
  const at::Tensor q_inv = so3::quat_inv(rotation(transform));
  const at::Tensor a_tau = a.narrow(-1, 0, 3), a_phi = a.narrow(-1, 3, 3), a_sigma = a.narrow(-1, 6, 1);
  const at::Tensor r_tau = so3::rotate(q_inv, a_tau);
  const at::Tensor t = translation(transform).expand_as(r_tau);
  const at::Tensor s = scale(transform);
  const at::Tensor out_tau = s * r_tau;
  const at::Tensor out_phi = so3::rotate(q_inv, a_phi - detail::cross3(t, a_tau));
  const at::Tensor out_sigma = a_sigma - (t * a_tau).sum(-1, true);
  return at::cat({out_tau, out_phi, out_sigma}, -1);
}

at::Tensor retr(const at::Tensor& transform, const at::Tensor& xi) {
  return sim3::mul(sim3::exp(xi), transform);
}

at::Tensor matrix(const at::Tensor& transform) {
  check_transform(transform, "transform");
  const at::Tensor sr = scale(transform).unsqueeze(-1) * so3::matrix(rotation(transform));
  const at::Tensor top = at::cat({sr, translation(transform).unsqueeze(-1)}, -1);
  at::Tensor bottom = at::zeros_like(top.narrow(-2, 0, 1));
  bottom = bottom + at::tensor({0.0, 0.0, 0.0, 1.0}, top.options());
  return at::cat({top, bottom}, -2);
}

at::Tensor from_matrix(const at::Tensor& m) {
  FSLAM_CHECK(m.dim() >= 2 && m.size(-1) == 4 && m.size(-2) == 4, "matrix must be [..., 4, 4], got ", m.sizes());
  const at::Tensor sr = m.narrow(-2, 0, 3).narrow(-1, 0, 3);
  const at::Tensor det = at::linalg_det(sr);
  device::check_values((det > 0).all(), "matrix's linear block must have a positive determinant (a proper similarity)");
  const at::Tensor s = at::pow(det, 1.0 / 3.0).unsqueeze(-1);
  const at::Tensor t = m.narrow(-2, 0, 3).select(-1, 3);
  return at::cat({t, so3::from_matrix(sr / s.unsqueeze(-1)), s}, -1);
}

at::Tensor from_se3(const at::Tensor& pose) {
  FSLAM_CHECK(pose.dim() >= 1 && pose.size(-1) == 7, "pose must be [..., 7], got ", pose.sizes());
  return at::cat({pose, at::ones_like(pose.narrow(-1, 0, 1))}, -1);
}

at::Tensor to_se3(const at::Tensor& transform) {
  check_transform(transform, "transform");
  return transform.narrow(-1, 0, 7);
}

}  // namespace fslam::geom::sim3
