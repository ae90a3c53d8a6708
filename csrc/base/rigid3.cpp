#include "fslam/base/rigid3.h"

#include <Eigen/SVD>
#include <cmath>

#include "fslam/util/check.h"

namespace fslam::base {

Rigid3d Rigid3d::inverse() const {
  const Eigen::Quaterniond inverse_rotation = rotation.normalized().conjugate();
  return {inverse_rotation, -(inverse_rotation * translation)};
}

Eigen::Matrix4d Rigid3d::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation.normalized().toRotationMatrix();
  m.topRightCorner<3, 1>() = translation;
  return m;
}

std::array<double, 7> Rigid3d::to_array() const {
  return {translation.x(), translation.y(), translation.z(), rotation.x(), rotation.y(), rotation.z(), rotation.w()};
}

Rigid3d Rigid3d::from_array(const std::array<double, 7>& v) {
  return {Eigen::Quaterniond(v[6], v[3], v[4], v[5]), Eigen::Vector3d(v[0], v[1], v[2])};
}

Rigid3d operator*(const Rigid3d& c_from_b, const Rigid3d& b_from_a) {
  const Eigen::Quaterniond q_cb = c_from_b.rotation.normalized(), q_ba = b_from_a.rotation.normalized();
  return {(q_cb * q_ba).normalized(), q_cb * b_from_a.translation + c_from_b.translation};
}

Eigen::Vector3d operator*(const Rigid3d& b_from_a, const Eigen::Vector3d& x_a) {
  return b_from_a.rotation * x_a + b_from_a.translation;
}

Eigen::Quaterniond checked_quaternion(double w, double x, double y, double z, const std::filesystem::path& path,
                                      std::size_t line) {
  // Summed in this order (not Eigen's vectorised norm): the sequence readers' poses, and with them the oracle flow,
  // stay bit for bit those of earlier versions.
  const double norm = std::sqrt(x * x + y * y + z * z + w * w);
  FSLAM_CHECK(norm > 1e-6, path.string(), ":", line, ": quaternion has zero norm");
  FSLAM_CHECK(std::isfinite(norm), path.string(), ":", line, ": quaternion norm overflows (components too large)");
  return Eigen::Quaterniond(w / norm, x / norm, y / norm, z / norm);
}

Eigen::Quaterniond nearest_rotation(const Eigen::Matrix3d& r, const std::filesystem::path& path, std::size_t line) {
  const double determinant = r.determinant();
  FSLAM_CHECK(determinant > 0.5 && determinant < 1.5, path.string(), ":", line,
              ": the 3x3 part is not a rotation (determinant ", determinant, ")");
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v_t = svd.matrixV().transpose();
  Eigen::Matrix3d rotation = u * v_t;
  if (rotation.determinant() < 0) rotation = u * Eigen::Vector3d(1, 1, -1).asDiagonal() * v_t;
  FSLAM_CHECK((rotation - r).cwiseAbs().maxCoeff() < 0.1, path.string(), ":", line,
              ": the 3x3 part is not a rotation matrix");
  return Eigen::Quaterniond(rotation).normalized();
}

}  // namespace fslam::base
