// SE(3) on tensors of any batch shape: T = (t, q) stored as [..., 7] = (tx, ty, tz, qx, qy, qz, qw), acting on
// points as T·p = R(q)·p + t. Poses in fslam are world→camera ("cam_from_world", DESIGN.md §3).
//
// Tangent vectors ξ = (τ, φ) ∈ R⁶ ([..., 6]), translation part first. Exp(ξ) = (V(φ)·τ, Exp_SO3(φ)) with
// V = I + (1 − cos θ)/θ²·Φ + (θ − sin θ)/θ³·Φ², Φ = hat(φ), θ = |φ|. Updates are left-multiplied:
// retr(T, ξ) = Exp(ξ)·T. The adjoint satisfies T·Exp(ξ)·T⁻¹ = Exp(Adj(T)·ξ) with
// Adj(T) = [[R, hat(t)·R], [0, R]].
//
// Batch dimensions broadcast in mul/act/adj. All functions are differentiable ATen composites.
#pragma once

#include <ATen/core/Tensor.h>

namespace fslam::geom::se3 {

// Identity poses of the given batch shape.
at::Tensor identity(at::IntArrayRef batch_shape, const at::TensorOptions& options);
at::Tensor exp(const at::Tensor& xi);
at::Tensor log(const at::Tensor& pose);
at::Tensor inv(const at::Tensor& pose);
// a·b (apply b, then a).
at::Tensor mul(const at::Tensor& a, const at::Tensor& b);
// T·p for points [..., 3], or homogeneous points [..., 4] = (x, y, z, w) ↦ (R·xyz + t·w, w).
at::Tensor act(const at::Tensor& pose, const at::Tensor& points);
// Adj(T) as a matrix [..., 6, 6].
at::Tensor adj_matrix(const at::Tensor& pose);
// Adj(T)·ξ and Adj(T)ᵀ·a without forming the matrix.
at::Tensor adj(const at::Tensor& pose, const at::Tensor& xi);
at::Tensor adjT(const at::Tensor& pose, const at::Tensor& a);
// Exp(ξ)·T (left retraction).
at::Tensor retr(const at::Tensor& pose, const at::Tensor& xi);
// Homogeneous matrix [..., 4, 4], and back (the rotation block must be orthonormal).
at::Tensor matrix(const at::Tensor& pose);
at::Tensor from_matrix(const at::Tensor& matrix);

}  // namespace fslam::geom::se3
