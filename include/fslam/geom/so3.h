// SO(3) on unit quaternions stored as [..., 4] = (qx, qy, qz, qw), any batch shape, any floating dtype.
//
// Rotation vectors φ ∈ R³ ([..., 3]) map to rotations by Exp(φ) = exp(hat(φ)); log returns θ ∈ [0, π].
// Every function is built from differentiable ATen ops: autograd differentiates through them, including at
// θ = 0 (Taylor branches, selected with where() on safe operands so no branch produces NaN gradients).
#pragma once

#include <ATen/core/Tensor.h>

namespace fslam::geom::so3 {

// Below this θ² the closed forms are replaced by Taylor series (accurate to ~1e-16 relative there; the closed
// forms lose digits to cancellation only well below it).
inline constexpr double kSmallAngleSquared = 1e-2;

// hat(φ): the skew matrix [..., 3, 3] with hat(φ)·p = φ × p.
at::Tensor hat(const at::Tensor& phi);
// Exp: [..., 3] → unit quaternion [..., 4].
at::Tensor exp(const at::Tensor& phi);
// Log: unit quaternion [..., 4] → rotation vector [..., 3] with |φ| ≤ π (q and −q give the same φ).
at::Tensor log(const at::Tensor& q);
// Quaternion product a ⊗ b (rotation a after b); batch dimensions broadcast.
at::Tensor quat_mul(const at::Tensor& a, const at::Tensor& b);
// Inverse of a unit quaternion (its conjugate).
at::Tensor quat_inv(const at::Tensor& q);
// R(q)·p for p [..., 3]; batch dimensions broadcast. Valid for unit q (the two forms it switches between, by how
// many points share a quaternion, agree on unit quaternions only).
at::Tensor rotate(const at::Tensor& q, const at::Tensor& p);
// Rotation matrix [..., 3, 3].
at::Tensor matrix(const at::Tensor& q);
// Unit quaternion from a rotation matrix [..., 3, 3] (Shepperd's method; qw ≥ 0).
at::Tensor from_matrix(const at::Tensor& rotation);

}  // namespace fslam::geom::so3
