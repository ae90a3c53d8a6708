// The one trajectory type: stamped camera→world poses in float64 (DESIGN.md §3, "trajectories on disk"), as every
// trajectory file holds them and the metrics read them. Positions and orientations are stored apart (not as
// std::vector<Rigid3d>) because alignment and the metrics work on the positions alone.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

#include "fslam/base/rigid3.h"

namespace fslam::base {

// Pose i maps a point from camera i to the world: x_world = orientations[i] * x_cam + positions[i].
// `stamps` are seconds; empty when the file format has none (KITTI), in which case poses are paired by index.
struct Trajectory {
  std::vector<double> stamps;
  std::vector<Eigen::Vector3d> positions;        // camera centre in the world frame
  std::vector<Eigen::Quaterniond> orientations;  // world_from_cam rotation, unit quaternions
  std::string source;                            // file it was read from (for messages), may be empty

  std::size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  bool has_stamps() const { return !stamps.empty(); }
  // 4×4 world_from_cam of pose i.
  Eigen::Matrix4d matrix(std::size_t i) const;
  Rigid3d world_from_cam(std::size_t i) const;
  // Appends a pose (stamp ignored when the trajectory has no stamps and `stamp` is NaN).
  void push_back(double stamp, const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation);
  void push_back(double stamp, const Rigid3d& world_from_cam);
  // The poses at `indices` (repeats allowed), in that order.
  Trajectory subset(const std::vector<std::size_t>& indices) const;
};

}  // namespace fslam::base
