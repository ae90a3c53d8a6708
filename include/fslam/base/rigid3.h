// The one rigid-transform type outside the tensor core: a rotation and a translation in float64, named by the frames
// it maps between (`cam_from_world` maps world points into the camera), as COLMAP's Rigid3d.
//
// The core's tensors hold the same transform as `[tx ty tz qx qy qz qw]` (DESIGN.md §3); to_array / from_array are
// the conversion at that boundary, and the order every text format of poses shares.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <filesystem>

namespace fslam::base {

struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // unit quaternion
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
      : rotation(rotation), translation(translation) {}

  // b_from_a.inverse() is a_from_b. The rotation is normalised first, so that a product of many keeps unit length.
  Rigid3d inverse() const;
  Eigen::Matrix4d matrix() const;
  // [tx ty tz qx qy qz qw].
  std::array<double, 7> to_array() const;
  static Rigid3d from_array(const std::array<double, 7>& values);
};

// c_from_b * b_from_a = c_from_a (rotation normalised after the product).
Rigid3d operator*(const Rigid3d& c_from_b, const Rigid3d& b_from_a);
// b_from_a * x_a = x_b.
Eigen::Vector3d operator*(const Rigid3d& b_from_a, const Eigen::Vector3d& x_a);

// The unit quaternion w + xi + yj + zk read from a file; a zero, overflowing or non-finite one is an error naming
// `path` and the 1-based `line`.
Eigen::Quaterniond checked_quaternion(double w, double x, double y, double z, const std::filesystem::path& path,
                                      std::size_t line);

// The rotation nearest to `r` (files round to 6-9 digits): U·diag(1, 1, ±1)·Vᵀ of its SVD. An error naming `path`
// and `line` when `r` is far from any rotation (determinant outside [0.5, 1.5] or an entry off by 0.1 or more).
Eigen::Quaterniond nearest_rotation(const Eigen::Matrix3d& r, const std::filesystem::path& path, std::size_t line);

}  // namespace fslam::base
