// Umeyama's least-squares similarity between two point sets (Umeyama, PAMI 1991), as evo computes it.
//
// Finds R ∈ SO(3), t, s > 0 minimising Σ_i ‖dst_i − (s·R·src_i + t)‖² (s fixed to 1 without scale):
//   μ_x, μ_y the means, σ_x² = (1/n) Σ ‖src_i − μ_x‖², Σ_xy = (1/n) Σ (dst_i − μ_y)(src_i − μ_x)ᵀ = U D Vᵀ,
//   S = diag(1, 1, det(U)·det(V) < 0 ? −1 : 1), R = U S Vᵀ, s = tr(D S) / σ_x², t = μ_y − s R μ_x.
// Degenerate inputs throw fslam::Error: fewer than 3 points, or a covariance of rank < 2 (all points equal or
// collinear: second singular value <= 1e-12 × the first).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace fslam::eval {

// x ↦ scale · rotation · x + translation.
struct Similarity3 {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;

  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return scale * (rotation * x) + translation; }
  Eigen::Matrix4d matrix() const;
};

// src, dst: [3, n], column i of src corresponds to column i of dst.
Similarity3 umeyama_alignment(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst, bool with_scale);

// none: identity; se3: rotation + translation; sim3: + scale; scale: scale only (evo's `-s` without `-a`: the
// Sim(3) fit's scale applied about the origin, no rotation or translation).
enum class Alignment { kNone, kSE3, kSim3, kScale };

Alignment parse_alignment(const std::string& name);  // "none", "se3", "sim3", "scale"
std::string to_string(Alignment alignment);

// The alignment that maps `est` onto `ref` (points paired by column) using the first `n_align` pairs
// (all when n_align < 0). Throws when n_align exceeds the number of pairs or the fit is degenerate.
Similarity3 fit_alignment(const Eigen::Matrix3Xd& est, const Eigen::Matrix3Xd& ref, Alignment alignment,
                          int n_align = -1);

}  // namespace fslam::eval
