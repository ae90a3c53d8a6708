// A finished SLAM run read back from its folder (`fslam slam --output DIR`; base/run_folder.h has the layout), for
// the viewer page and the map exports. Every missing or malformed file is an fslam::Error that names it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "fslam/base/ply.h"
#include "fslam/base/trajectory.h"

namespace fslam::eval {

// A pinhole camera: pixel (u, v) = (fx·x/z + cx, fy·y/z + cy), pixel centres at integer coordinates.
struct PinholeCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;  // pixels
};

struct ResultKeyframe {
  int64_t frame_index = 0;
  double stamp = 0;                  // seconds
  Eigen::Isometry3d world_from_cam;  // x_world = world_from_cam · x_cam
  PinholeCamera camera;              // at the working resolution
  std::filesystem::path image;       // keyframes/NNNNNN.png
  std::filesystem::path depth;       // depth/NNNNNN.npy
};

struct SlamResults {
  std::filesystem::path dir;
  base::Trajectory trajectory;            // every frame, camera→world
  std::vector<ResultKeyframe> keyframes;  // in keyframes.txt's order
  base::PointCloud cloud;                 // empty without cloud.ply; grey (128) where the file has no colours
};

SlamResults read_slam_results(const std::filesystem::path& dir);

// An inverse-depth map [height, width] row-major (depth/NNNNNN.npy).
struct InverseDepthMap {
  int height = 0, width = 0;
  std::vector<float> values;
};
InverseDepthMap read_inverse_depth(const std::filesystem::path& path);

}  // namespace fslam::eval
