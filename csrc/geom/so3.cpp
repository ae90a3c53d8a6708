#include "fslam/geom/so3.h"

#include <ATen/ATen.h>
#include <c10/util/accumulate.h>

#include "batch_ops.h"
#include "fslam/util/check.h"

namespace fslam::geom::so3 {
namespace {

void check_last_dim(const at::Tensor& t, int64_t size, const char* name) {
  FSLAM_CHECK(t.defined() && t.dim() >= 1 && t.size(-1) == size, name, " must have shape [..., ", size, "], got ",
              t.defined() ? t.sizes() : at::IntArrayRef{});
  FSLAM_CHECK(at::isFloatingType(t.scalar_type()), name, " must be a floating tensor, got ", t.scalar_type());
}

}  // namespace

at::Tensor hat(const at::Tensor& phi) {
  check_last_dim(phi, 3, "phi");
  const at::Tensor x = phi.select(-1, 0), y = phi.select(-1, 1), z = phi.select(-1, 2);
  const at::Tensor o = at::zeros_like(x);
  return at::stack({o, -z, y, z, o, -x, -y, x, o}, -1).unflatten(-1, {3, 3});
}

at::Tensor exp(const at::Tensor& phi) {
  check_last_dim(phi, 3, "phi");
  const at::Tensor theta2 = (phi * phi).sum(-1, true);
  const at::Tensor small = theta2 < kSmallAngleSquared;
  const at::Tensor theta = at::sqrt(at::where(small, at::ones_like(theta2), theta2));
  const at::Tensor half = 0.5 * theta;
  // sin(θ/2)/θ and cos(θ/2), with their Taylor series for small θ.
  const at::Tensor t2 = theta2;
  const at::Tensor small_imag = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0 - t2 * t2 * t2 / 645120.0;
  const at::Tensor small_real = 1.0 - t2 / 8.0 + t2 * t2 / 384.0 - t2 * t2 * t2 / 46080.0;
  const at::Tensor imag = at::where(small, small_imag, at::sin(half) / theta);
  const at::Tensor real = at::where(small, small_real, at::cos(half));
  return at::cat({imag * phi, real}, -1);
}

at::Tensor log(const at::Tensor& q) {
  check_last_dim(q, 4, "q");
  // q and −q are the same rotation: take qw ≥ 0 so that θ ≤ π.
  const at::Tensor sign =
      at::where(q.narrow(-1, 3, 1) < 0, -at::ones_like(q.narrow(-1, 3, 1)), at::ones_like(q.narrow(-1, 3, 1)));
  const at::Tensor v = q.narrow(-1, 0, 3) * sign;
  const at::Tensor w = q.narrow(-1, 3, 1) * sign;
  const at::Tensor n2 = (v * v).sum(-1, true);
  // |v| = sin(θ/2): small when θ² < kSmallAngleSquared.
  const at::Tensor small = n2 < 0.25 * kSmallAngleSquared;
  const at::Tensor n = at::sqrt(at::where(small, at::ones_like(n2), n2));
  // φ = 2·atan(n/w)/n · v; for small n, atan(x)/x = 1 − x²/3 + x⁴/5 − x⁶/7 + x⁸/9 with x = n/w (w ≈ 1 there).
  const at::Tensor w_safe = at::where(small, w, at::ones_like(w));
  const at::Tensor x2 = n2 / (w_safe * w_safe);
  const at::Tensor series = 1.0 - x2 / 3.0 + x2 * x2 / 5.0 - x2 * x2 * x2 / 7.0 + x2 * x2 * x2 * x2 / 9.0;
  const at::Tensor scale = at::where(small, 2.0 * series / w_safe, 2.0 * at::atan2(n, w) / n);
  return scale * v;
}

at::Tensor quat_mul(const at::Tensor& a, const at::Tensor& b) {
  check_last_dim(a, 4, "a");
  check_last_dim(b, 4, "b");
  const at::Tensor av = a.narrow(-1, 0, 3), aw = a.narrow(-1, 3, 1);
  const at::Tensor bv = b.narrow(-1, 0, 3), bw = b.narrow(-1, 3, 1);
  const at::Tensor v = aw * bv + bw * av + detail::cross3(av, bv);  // linalg_cross broadcasts
  const at::Tensor w = aw * bw - (av * bv).sum(-1, true);
  return at::cat({v, w}, -1);
}

at::Tensor quat_inv(const at::Tensor& q) {
  check_last_dim(q, 4, "q");
  return at::cat({-q.narrow(-1, 0, 3), q.narrow(-1, 3, 1)}, -1);
}

at::Tensor rotate(const at::Tensor& q, const at::Tensor& p) {
  check_last_dim(q, 4, "q");
  check_last_dim(p, 3, "p");
  // One rotation shared by many points (an edge's pose over its pixels): its matrix once, then three multiply-adds
  // per point, about 3x fewer passes over the points than the two cross products below.
  constexpr int64_t kSharedPoints = 4;
  const int64_t points =
      c10::multiply_integers(at::infer_size(q.sizes().slice(0, q.dim() - 1), p.sizes().slice(0, p.dim() - 1)));
  if (points >= kSharedPoints * (q.numel() / 4)) {
    const at::Tensor r = matrix(q);  // column l, r.select(-1, l), is [..., 3]
    const at::Tensor out = r.select(-1, 0) * p.narrow(-1, 0, 1);
    return at::addcmul(at::addcmul(out, r.select(-1, 1), p.narrow(-1, 1, 1)), r.select(-1, 2), p.narrow(-1, 2, 1));
  }
  const auto [qb, pb] = detail::broadcast_batch(q, p);
  const at::Tensor v = qb.narrow(-1, 0, 3), w = qb.narrow(-1, 3, 1);
  // p + 2w(v × p) + 2v × (v × p), valid for unit q.
  const at::Tensor uv = 2.0 * detail::cross3(v, pb);
  return pb + w * uv + detail::cross3(v, uv);
}

at::Tensor matrix(const at::Tensor& q) {
  check_last_dim(q, 4, "q");
  const at::Tensor x = q.select(-1, 0), y = q.select(-1, 1), z = q.select(-1, 2), w = q.select(-1, 3);
  return at::stack({1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), 2 * (x * y + z * w),
                    1 - 2 * (x * x + z * z), 2 * (y * z - x * w), 2 * (x * z - y * w), 2 * (y * z + x * w),
                    1 - 2 * (x * x + y * y)},
                   -1)
      .unflatten(-1, {3, 3});
}

at::Tensor from_matrix(const at::Tensor& rotation) {
  FSLAM_CHECK(rotation.dim() >= 2 && rotation.size(-1) == 3 && rotation.size(-2) == 3,
              "rotation must have shape [..., 3, 3], got ", rotation.sizes());
  auto r = [&](int i, int j) { return rotation.select(-2, i).select(-1, j); };
  // Shepperd: of the four expressions 4qw², 4qx², 4qy², 4qz² take the largest, and divide by its square root.
  const at::Tensor t_w = 1 + r(0, 0) + r(1, 1) + r(2, 2);
  const at::Tensor t_x = 1 + r(0, 0) - r(1, 1) - r(2, 2);
  const at::Tensor t_y = 1 - r(0, 0) + r(1, 1) - r(2, 2);
  const at::Tensor t_z = 1 - r(0, 0) - r(1, 1) + r(2, 2);
  auto candidate = [](const at::Tensor& t, std::vector<at::Tensor> parts) {
    const at::Tensor denom = 2 * at::sqrt(at::clamp_min(t, 1e-12));
    return at::stack(parts, -1) / denom.unsqueeze(-1);
  };
  const at::Tensor q_w = candidate(t_w, {r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1), t_w});
  const at::Tensor q_x = candidate(t_x, {t_x, r(0, 1) + r(1, 0), r(0, 2) + r(2, 0), r(2, 1) - r(1, 2)});
  const at::Tensor q_y = candidate(t_y, {r(0, 1) + r(1, 0), t_y, r(1, 2) + r(2, 1), r(0, 2) - r(2, 0)});
  const at::Tensor q_z = candidate(t_z, {r(0, 2) + r(2, 0), r(1, 2) + r(2, 1), t_z, r(1, 0) - r(0, 1)});
  const at::Tensor choice = at::stack({t_w, t_x, t_y, t_z}, -1).argmax(-1, true).unsqueeze(-1).expand([&] {
    auto sizes = t_w.sizes().vec();
    sizes.push_back(1);
    sizes.push_back(4);
    return sizes;
  }());
  at::Tensor q = at::stack({q_w, q_x, q_y, q_z}, -2).gather(-2, choice).squeeze(-2);
  q = q / q.norm(2, -1, true);
  const at::Tensor sign =
      at::where(q.narrow(-1, 3, 1) < 0, -at::ones_like(q.narrow(-1, 3, 1)), at::ones_like(q.narrow(-1, 3, 1)));
  return q * sign;
}

}  // namespace fslam::geom::so3
