// Sim(3) on tensors of any batch shape: S = (t, q, s) stored as [..., 8] = (tx, ty, tz, qx, qy, qz, qw, s), s > 0,
// acting on points as S·p = s·R(q)·p + t.
//
// Tangent vectors ξ = (τ, φ, σ) ∈ R⁷ ([..., 7]); Exp(ξ) = exp of the 4×4 generator [[hat(φ) + σI, τ], [0, 0]], so
// s = e^σ, R = Exp_SO3(φ), t = W(φ, σ)·τ with W = ∫₀¹ exp(u·(hat(φ) + σI)) du. W is evaluated exactly through a
// matrix exponential (Van Loan's block construction), which needs no case analysis in θ and σ and is
// differentiable. Adj(S) = [[sR, hat(t)·R, −t], [0, R, 0], [0, 0, 1]] satisfies S·Exp(ξ)·S⁻¹ = Exp(Adj(S)·ξ).
#pragma once

#include <ATen/core/Tensor.h>

namespace fslam::geom::sim3 {

at::Tensor identity(at::IntArrayRef batch_shape, const at::TensorOptions& options);
at::Tensor exp(const at::Tensor& xi);
at::Tensor log(const at::Tensor& transform);
at::Tensor inv(const at::Tensor& transform);
at::Tensor mul(const at::Tensor& a, const at::Tensor& b);
// S·p for points [..., 3], or homogeneous [..., 4] = (x, y, z, w) ↦ (sR·xyz + t·w, w).
at::Tensor act(const at::Tensor& transform, const at::Tensor& points);
at::Tensor adj_matrix(const at::Tensor& transform);
at::Tensor adj(const at::Tensor& transform, const at::Tensor& xi);
at::Tensor adjT(const at::Tensor& transform, const at::Tensor& a);
// Exp(ξ)·S (left retraction).
at::Tensor retr(const at::Tensor& transform, const at::Tensor& xi);
// [..., 4, 4] = [[sR, t], [0, 1]], and back (s from the determinant's cube root).
at::Tensor matrix(const at::Tensor& transform);
at::Tensor from_matrix(const at::Tensor& matrix);
// Embedding of SE(3) poses [..., 7] (s = 1), and the SE(3) part of a similarity (drops s).
at::Tensor from_se3(const at::Tensor& pose);
at::Tensor to_se3(const at::Tensor& transform);

}  // namespace fslam::geom::sim3
