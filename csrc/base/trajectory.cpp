#include "fslam/base/trajectory.h"

#include <cmath>

#include "fslam/util/check.h"

namespace fslam::base {

Eigen::Matrix4d Trajectory::matrix(std::size_t i) const {
  FSLAM_CHECK(i < size(), "Trajectory::matrix: index ", i, " out of range (", size(), " poses)");
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = orientations[i].normalized().toRotationMatrix();
  m.topRightCorner<3, 1>() = positions[i];
  return m;
}

Rigid3d Trajectory::world_from_cam(std::size_t i) const {
  FSLAM_CHECK(i < size(), "Trajectory::world_from_cam: index ", i, " out of range (", size(), " poses)");
  return {orientations[i], positions[i]};
}

void Trajectory::push_back(double stamp, const Rigid3d& world_from_cam) {
  push_back(stamp, world_from_cam.translation, world_from_cam.rotation);
}

void Trajectory::push_back(double stamp, const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation) {
  if (!std::isnan(stamp)) {
    FSLAM_CHECK(stamps.size() == positions.size(), "Trajectory::push_back: mixing stamped and unstamped poses");
    stamps.push_back(stamp);
  } else {
    FSLAM_CHECK(stamps.empty(), "Trajectory::push_back: mixing stamped and unstamped poses");
  }
  positions.push_back(position);
  orientations.push_back(orientation);
}

Trajectory Trajectory::subset(const std::vector<std::size_t>& indices) const {
  Trajectory out;
  out.source = source;
  out.positions.reserve(indices.size());
  out.orientations.reserve(indices.size());
  for (std::size_t i : indices) {
    FSLAM_CHECK(i < size(), "Trajectory::subset: index ", i, " out of range (", size(), " poses)");
    if (has_stamps()) out.stamps.push_back(stamps[i]);
    out.positions.push_back(positions[i]);
    out.orientations.push_back(orientations[i]);
  }
  return out;
}

}  // namespace fslam::base
