#include "fslam/eval/slam_results.h"

#include <ATen/core/Tensor.h>

#include <fstream>
#include <sstream>
#include <string>

#include "fslam/base/trajectory_io.h"
#include "fslam/io/npy.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace fs = std::filesystem;
namespace {

void check_file(const fs::path& path, const char* what) {
  FSLAM_CHECK(fs::is_regular_file(path), "SLAM results: ", path.string(), " (", what, ") does not exist");
}

// keyframes/cameras.txt: one "frame_index fx fy cx cy width height" line per keyframe.
std::vector<std::pair<int64_t, PinholeCamera>> read_cameras(const fs::path& path) {
  check_file(path, "keyframe intrinsics; written by fslam slam since the viewer's release");
  std::ifstream in(path);
  std::vector<std::pair<int64_t, PinholeCamera>> cameras;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::istringstream fields(line);
    int64_t frame_index = 0;
    PinholeCamera c;
    std::string rest;
    FSLAM_CHECK(fields >> frame_index >> c.fx >> c.fy >> c.cx >> c.cy >> c.width >> c.height && !(fields >> rest),
                path.string(), ":", number, ": expected 'frame_index fx fy cx cy width height', got '", line, "'");
    FSLAM_CHECK(c.fx > 0 && c.fy > 0 && c.width > 0 && c.height > 0, path.string(), ":", number,
                ": focal lengths and image size must be positive");
    cameras.emplace_back(frame_index, c);
  }
  return cameras;
}

}  // namespace

InverseDepthMap read_inverse_depth(const fs::path& path) {
  check_file(path, "keyframe inverse depth");
  const at::Tensor disp = io::read_npy(path);
  FSLAM_CHECK(disp.dim() == 2 && disp.scalar_type() == at::kFloat, path.string(),
              ": expected a 2-D float32 inverse-depth map, got ", disp.dim(), " dimensions of ", disp.dtype().name());
  InverseDepthMap map;
  map.height = static_cast<int>(disp.size(0));
  map.width = static_cast<int>(disp.size(1));
  const float* data = disp.data_ptr<float>();
  map.values.assign(data, data + disp.numel());
  return map;
}

SlamResults read_slam_results(const fs::path& dir) {
  FSLAM_CHECK(fs::is_directory(dir), "SLAM results: ", dir.string(), " is not a directory (fslam slam --output DIR)");
  SlamResults results;
  results.dir = dir;
  check_file(dir / "trajectory.txt", "every frame's pose");
  check_file(dir / "keyframes.txt", "the keyframes' poses");
  results.trajectory = base::read_tum_trajectory(dir / "trajectory.txt");
  const base::Trajectory keyframes = base::read_tum_trajectory(dir / "keyframes.txt");
  const auto cameras = read_cameras(dir / "keyframes" / "cameras.txt");
  FSLAM_CHECK(cameras.size() == keyframes.size(), (dir / "keyframes" / "cameras.txt").string(), " has ", cameras.size(),
              " keyframes, ", (dir / "keyframes.txt").string(), " ", keyframes.size());
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    ResultKeyframe k;
    k.frame_index = cameras[i].first;
    k.camera = cameras[i].second;
    k.stamp = keyframes.stamps[i];
    k.world_from_cam = Eigen::Isometry3d(keyframes.matrix(i));
    char stem[32];
    std::snprintf(stem, sizeof(stem), "%06lld", static_cast<long long>(k.frame_index));
    k.image = dir / "keyframes" / (std::string(stem) + ".png");
    k.depth = dir / "depth" / (std::string(stem) + ".npy");
    check_file(k.image, "keyframe image");
    check_file(k.depth, "keyframe inverse depth");
    results.keyframes.push_back(k);
  }
  if (fs::exists(dir / "cloud.ply")) {
    results.cloud = base::read_ply(dir / "cloud.ply");
    if (!results.cloud.has_colours()) results.cloud.colours.assign(results.cloud.points.size(), {128, 128, 128});
  }
  return results;
}

}  // namespace fslam::eval
