// A SLAM results directory with known contents (what `fslam slam --output DIR` writes, slam/slam_outputs.h), for the
// tests of the results reader, the map exports and the viewer page.
#pragma once

#include <ATen/ATen.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "fslam/base/ply.h"
#include "fslam/eval/slam_results.h"
#include "fslam/io/npy.h"

namespace fslam::eval::testing {

struct FixtureKeyframe {
  int64_t frame_index = 0;
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  float inverse_depth = 0.5f;   // the same everywhere on the grid
  cv::Vec3b colour{0, 0, 255};  // the image's colour (BGR)
};

// Grid 6×8 (h×w), working resolution 48×64, fx = fy = 40, cx = 31.5, cy = 23.5; stamps = frame_index / 10.
inline PinholeCamera fixture_camera() {
  return {40, 40, 31.5, 23.5, 64, 48};
}

inline std::string tum_line(double stamp, const Eigen::Isometry3d& world_from_cam) {
  const Eigen::Quaterniond q(world_from_cam.rotation());
  const Eigen::Vector3d t = world_from_cam.translation();
  char line[256];
  std::snprintf(line, sizeof(line), "%.9f %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", stamp, t.x(), t.y(), t.z(),
                q.x(), q.y(), q.z(), q.w());
  return line;
}

inline void write_results_dir(const std::filesystem::path& dir, const std::vector<FixtureKeyframe>& keyframes,
                              const base::PointCloud& cloud) {
  namespace fs = std::filesystem;
  fs::create_directories(dir / "depth");
  fs::create_directories(dir / "keyframes");
  std::ofstream trajectory(dir / "trajectory.txt"), keyframe_poses(dir / "keyframes.txt"),
      cameras(dir / "keyframes" / "cameras.txt");
  const PinholeCamera c = fixture_camera();
  for (const FixtureKeyframe& k : keyframes) {
    trajectory << tum_line(k.frame_index / 10.0, k.world_from_cam);
    keyframe_poses << tum_line(k.frame_index / 10.0, k.world_from_cam);
    cameras << k.frame_index << " " << c.fx << " " << c.fy << " " << c.cx << " " << c.cy << " " << c.width << " "
            << c.height << "\n";
    char stem[32];
    std::snprintf(stem, sizeof(stem), "%06lld", static_cast<long long>(k.frame_index));
    io::write_npy(dir / "depth" / (std::string(stem) + ".npy"), at::full({c.height / 8, c.width / 8}, k.inverse_depth));
    cv::imwrite((dir / "keyframes" / (std::string(stem) + ".png")).string(),
                cv::Mat(c.height / 8, c.width / 8, CV_8UC3, cv::Scalar(k.colour[0], k.colour[1], k.colour[2])));
  }
  if (!cloud.points.empty()) base::write_ply(dir / "cloud.ply", cloud);
}

}  // namespace fslam::eval::testing
