#include "fslam/eval/depth_fusion.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "fslam/base/dataset_registry.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"

namespace fslam::eval {

void DepthFusionOptions::check() const {
  FSLAM_CHECK(frame_stride > 0, "depth fusion: frame_stride must be > 0, got ", frame_stride);
  FSLAM_CHECK(pixel_stride > 0, "depth fusion: pixel_stride must be > 0, got ", pixel_stride);
  FSLAM_CHECK(max_depth > 0, "depth fusion: max_depth must be > 0, got ", max_depth);
  FSLAM_CHECK(voxel_size >= 0 && std::isfinite(voxel_size), "depth fusion: voxel_size must be >= 0, got ", voxel_size);
}

std::vector<Eigen::Vector3d> voxel_downsample(const std::vector<Eigen::Vector3d>& points, double voxel_size) {
  FSLAM_CHECK(voxel_size > 0 && std::isfinite(voxel_size), "voxel_downsample: voxel_size must be > 0, got ",
              voxel_size);
  struct Cell {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::size_t count = 0;
  };
  std::map<std::array<long long, 3>, Cell> cells;
  for (const Eigen::Vector3d& p : points) {
    const std::array<long long, 3> key = {static_cast<long long>(std::floor(p.x() / voxel_size)),
                                          static_cast<long long>(std::floor(p.y() / voxel_size)),
                                          static_cast<long long>(std::floor(p.z() / voxel_size))};
    Cell& cell = cells[key];
    cell.sum += p;
    ++cell.count;
  }
  std::vector<Eigen::Vector3d> out;
  out.reserve(cells.size());
  for (const auto& [key, cell] : cells) out.push_back(cell.sum / static_cast<double>(cell.count));
  return out;
}

std::vector<Eigen::Vector3d> fuse_7scenes_depth(const std::filesystem::path& seq_dir,
                                                const DepthFusionOptions& options) {
  options.check();
  FSLAM_CHECK(std::filesystem::is_directory(seq_dir), "7-Scenes: ", seq_dir.string(), " is not a directory");
  const auto [fx, fy, cx, cy] = base::seven_scenes_intrinsics();
  const double depth_scale = base::dataset_info(base::Dataset::kSevenScenes).depth_scale;
  const std::string suffix = ".depth.png";
  std::vector<std::filesystem::path> depths;
  for (const auto& entry : std::filesystem::directory_iterator(seq_dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.rfind("frame-", 0) == 0 && name.size() > suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      depths.push_back(entry.path());
  }
  std::sort(depths.begin(), depths.end());
  FSLAM_CHECK(!depths.empty(), "7-Scenes: no frame-XXXXXX.depth.png in ", seq_dir.string());
  std::vector<Eigen::Vector3d> points;
  for (std::size_t k = 0; k < depths.size(); k += static_cast<std::size_t>(options.frame_stride)) {
    const std::string name = depths[k].filename().string();
    const std::filesystem::path pose_path = seq_dir / (name.substr(0, name.size() - suffix.size()) + ".pose.txt");
    if (!std::filesystem::is_regular_file(pose_path)) continue;
    const Eigen::Matrix4d world_from_cam = base::read_pose_matrix(pose_path);
    const cv::Mat depth = cv::imread(depths[k].string(), cv::IMREAD_UNCHANGED);
    FSLAM_CHECK(!depth.empty(), "7-Scenes: cannot read ", depths[k].string());
    FSLAM_CHECK(depth.type() == CV_16UC1, "7-Scenes: ", depths[k].string(), " is not a 16-bit single-channel PNG");
    const Eigen::Matrix3d r = world_from_cam.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = world_from_cam.topRightCorner<3, 1>();
    for (int v = 0; v < depth.rows; v += options.pixel_stride) {
      const auto* row = depth.ptr<std::uint16_t>(v);
      for (int u = 0; u < depth.cols; u += options.pixel_stride) {
        const unsigned raw = row[u];
        if (raw == 0 || raw == base::kSevenScenesInvalidDepth) continue;
        const double z = raw / depth_scale;
        if (z > options.max_depth) continue;
        points.push_back(r * Eigen::Vector3d((u - cx) / fx * z, (v - cy) / fy * z, z) + t);
      }
    }
  }
  FSLAM_CHECK(!points.empty(), "7-Scenes: no valid depth fused in ", seq_dir.string(),
              " (no posed frame-XXXXXX.depth.png with depths in (0, ", options.max_depth, "] m)");
  return options.voxel_size > 0 ? voxel_downsample(points, options.voxel_size) : points;
}

}  // namespace fslam::eval
