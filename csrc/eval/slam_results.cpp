#include "fslam/eval/slam_results.h"

#include <ATen/core/Tensor.h>

#include <string>

#include "fslam/base/run_folder.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/io/npy.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace fs = std::filesystem;
namespace {

void check_file(const fs::path& path, const char* what) {
  FSLAM_CHECK(fs::is_regular_file(path), "SLAM results: ", path.string(), " (", what, ") does not exist");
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
  const base::RunFolder folder(dir);
  check_file(folder.trajectory(), "every frame's pose");
  check_file(folder.keyframe_poses(), "the keyframes' poses");
  results.trajectory = base::read_tum_trajectory(folder.trajectory());
  const base::Trajectory keyframes = base::read_tum_trajectory(folder.keyframe_poses());
  check_file(folder.cameras(), "keyframe intrinsics; written by fslam slam since the viewer's release");
  const std::vector<base::KeyframeCamera> cameras = base::read_keyframe_cameras(folder.cameras());
  FSLAM_CHECK(cameras.size() == keyframes.size(), folder.cameras().string(), " has ", cameras.size(), " keyframes, ",
              folder.keyframe_poses().string(), " ", keyframes.size());
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    const base::KeyframeCamera& c = cameras[i];
    ResultKeyframe k;
    k.frame_index = c.frame_index;
    k.camera = {c.fx, c.fy, c.cx, c.cy, static_cast<int>(c.width), static_cast<int>(c.height)};
    k.stamp = keyframes.stamps[i];
    k.world_from_cam = Eigen::Isometry3d(keyframes.matrix(i));
    k.image = folder.keyframe_image(k.frame_index);
    k.depth = folder.inverse_depth(k.frame_index);
    check_file(k.image, "keyframe image");
    check_file(k.depth, "keyframe inverse depth");
    results.keyframes.push_back(k);
  }
  if (fs::exists(folder.cloud())) {
    results.cloud = base::read_ply(folder.cloud());
    if (!results.cloud.has_colours()) results.cloud.colours.assign(results.cloud.points.size(), {128, 128, 128});
  }
  return results;
}

}  // namespace fslam::eval
