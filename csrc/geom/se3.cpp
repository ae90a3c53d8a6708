#include "fslam/geom/se3.h"

#include <ATen/ATen.h>

#include "batch_ops.h"
#include "fslam/geom/so3.h"
#include "fslam/util/check.h"

namespace fslam::geom::se3 {
namespace {

void check_pose(const at::Tensor& pose, const char* name) {
  FSLAM_CHECK(pose.defined() && pose.dim() >= 1 && pose.size(-1) == 7, name,
              " must be SE(3) poses [..., 7] (tx, ty, tz, qx, qy, qz, qw), got ",
              pose.defined() ? pose.sizes() : at::IntArrayRef{});
  FSLAM_CHECK(at::isFloatingType(pose.scalar_type()), name, " must be a floating tensor");
}

void check_tangent(const at::Tensor& xi, const char* name) {
  FSLAM_CHECK(xi.defined() && xi.dim() >= 1 && xi.size(-1) == 6, name, " must be se(3) vectors [..., 6] (τ, φ), got ",
              xi.defined() ? xi.sizes() : at::IntArrayRef{});
  FSLAM_CHECK(at::isFloatingType(xi.scalar_type()), name, " must be a floating tensor");
}

at::Tensor translation(const at::Tensor& pose) {
  return pose.narrow(-1, 0, 3);
}
at::Tensor rotation(const at::Tensor& pose) {
  return pose.narrow(-1, 3, 4);
}

// Coefficients A = (1 − cos θ)/θ², B = (θ − sin θ)/θ³ of V, with Taylor series below kSmallAngleSquared.
std::pair<at::Tensor, at::Tensor> v_coefficients(const at::Tensor& phi) {
  const at::Tensor t2 = (phi * phi).sum(-1, true);
  const at::Tensor small = t2 < so3::kSmallAngleSquared;
  const at::Tensor t2_safe = at::where(small, at::ones_like(t2), t2);
  const at::Tensor theta = at::sqrt(t2_safe);
  const at::Tensor a_small = 0.5 - t2 / 24.0 + t2 * t2 / 720.0 - t2 * t2 * t2 / 40320.0;
  const at::Tensor b_small = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362880.0;
  const at::Tensor a = at::where(small, a_small, (1.0 - at::cos(theta)) / t2_safe);
  const at::Tensor b = at::where(small, b_small, (theta - at::sin(theta)) / (t2_safe * theta));
  return {a, b};
}

// C = (1 − θ·sin θ / (2(1 − cos θ)))/θ² of V⁻¹ = I − ½Φ + C·Φ².
at::Tensor v_inverse_coefficient(const at::Tensor& phi) {
  const at::Tensor t2 = (phi * phi).sum(-1, true);
  const at::Tensor small = t2 < so3::kSmallAngleSquared;
  const at::Tensor t2_safe = at::where(small, at::ones_like(t2), t2);
  const at::Tensor theta = at::sqrt(t2_safe);
  const at::Tensor c_small = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1209600.0;
  const at::Tensor c_large = (1.0 - theta * at::sin(theta) / (2.0 * (1.0 - at::cos(theta)))) / t2_safe;
  return at::where(small, c_small, c_large);
}

}  // namespace

at::Tensor identity(at::IntArrayRef batch_shape, const at::TensorOptions& options) {
  std::vector<int64_t> shape(batch_shape.begin(), batch_shape.end());
  shape.push_back(7);
  at::Tensor pose = at::zeros(shape, options);
  pose.select(-1, 6).fill_(1.0);
  return pose;
}

at::Tensor exp(const at::Tensor& xi) {
  check_tangent(xi, "xi");
  const at::Tensor tau = xi.narrow(-1, 0, 3), phi = xi.narrow(-1, 3, 3);
  const auto [a, b] = v_coefficients(phi);
  const at::Tensor phi_tau = detail::cross3(phi, tau);
  const at::Tensor t = tau + a * phi_tau + b * detail::cross3(phi, phi_tau);
  return at::cat({t, so3::exp(phi)}, -1);
}

at::Tensor log(const at::Tensor& pose) {
  check_pose(pose, "pose");
  const at::Tensor phi = so3::log(rotation(pose));
  const at::Tensor t = translation(pose);
  const at::Tensor phi_t = detail::cross3(phi, t);
  const at::Tensor tau = t - 0.5 * phi_t + v_inverse_coefficient(phi) * detail::cross3(phi, phi_t);
  return at::cat({tau, phi}, -1);
}

at::Tensor inv(const at::Tensor& pose) {
  check_pose(pose, "pose");
  const at::Tensor q_inv = so3::quat_inv(rotation(pose));
  return at::cat({-so3::rotate(q_inv, translation(pose)), q_inv}, -1);
}

at::Tensor mul(const at::Tensor& a, const at::Tensor& b) {
  check_pose(a, "a");
  check_pose(b, "b");
  const auto [ab, bb] = detail::broadcast_batch(a, b);
  const at::Tensor t = so3::rotate(rotation(ab), translation(bb)) + translation(ab);
  return at::cat({t, so3::quat_mul(rotation(ab), rotation(bb))}, -1);
}

at::Tensor act(const at::Tensor& pose, const at::Tensor& points) {
  check_pose(pose, "pose");
  FSLAM_CHECK(points.dim() >= 1 && (points.size(-1) == 3 || points.size(-1) == 4),
              "points must be [..., 3] or homogeneous [..., 4], got ", points.sizes());
  if (points.size(-1) == 3) return so3::rotate(rotation(pose), points) + translation(pose);
  const at::Tensor w = points.narrow(-1, 3, 1);
  const at::Tensor xyz = so3::rotate(rotation(pose), points.narrow(-1, 0, 3)) + translation(pose) * w;
  return at::cat({xyz, w.expand_as(xyz.narrow(-1, 0, 1))}, -1);
}

at::Tensor adj_matrix(const at::Tensor& pose) {
  check_pose(pose, "pose");
  const at::Tensor r = so3::matrix(rotation(pose));
  const at::Tensor tr = at::matmul(so3::hat(translation(pose)), r);
  const at::Tensor zero = at::zeros_like(r);
  return at::cat({at::cat({r, tr}, -1), at::cat({zero, r}, -1)}, -2);
}

at::Tensor adj(const at::Tensor& pose, const at::Tensor& xi) {
  check_pose(pose, "pose");
  check_tangent(xi, "xi");
  const at::Tensor q = rotation(pose);
  const at::Tensor r_phi = so3::rotate(q, xi.narrow(-1, 3, 3));
  const at::Tensor r_tau = so3::rotate(q, xi.narrow(-1, 0, 3));
  return at::cat({r_tau + detail::cross3(translation(pose).expand_as(r_phi), r_phi), r_phi}, -1);
}

at::Tensor adjT(const at::Tensor& pose, const at::Tensor& a) {
  check_pose(pose, "pose");
  check_tangent(a, "a");
  // Adj(T)ᵀ = [[Rᵀ, 0], [−Rᵀ·hat(t), Rᵀ]].
  const at::Tensor q_inv = so3::quat_inv(rotation(pose));
  const at::Tensor a_tau = a.narrow(-1, 0, 3), a_phi = a.narrow(-1, 3, 3);
  const at::Tensor t = translation(pose).expand_as(so3::rotate(q_inv, a_tau));
  return at::cat({so3::rotate(q_inv, a_tau), so3::rotate(q_inv, a_phi - detail::cross3(t, a_tau))}, -1);
}

at::Tensor retr(const at::Tensor& pose, const at::Tensor& xi) {
  return se3::mul(se3::exp(xi), pose);
}

at::Tensor matrix(const at::Tensor& pose) {
  check_pose(pose, "pose");
  const at::Tensor r = so3::matrix(rotation(pose));
  const at::Tensor top = at::cat({r, translation(pose).unsqueeze(-1)}, -1);
  at::Tensor bottom = at::zeros_like(top.narrow(-2, 0, 1));
  bottom = bottom + at::tensor({0.0, 0.0, 0.0, 1.0}, top.options());
  return at::cat({top, bottom}, -2);
}

at::Tensor from_matrix(const at::Tensor& m) {
  FSLAM_CHECK(m.dim() >= 2 && m.size(-1) == 4 && m.size(-2) == 4, "matrix must be [..., 4, 4], got ", m.sizes());
  const at::Tensor r = m.narrow(-2, 0, 3).narrow(-1, 0, 3);
  const at::Tensor t = m.narrow(-2, 0, 3).select(-1, 3);
  return at::cat({t, so3::from_matrix(r)}, -1);
}

}  // namespace fslam::geom::se3
