// Writing a SLAM run's results into its folder (base/run_folder.h has the layout), every file atomically. The
// keyframe images are at the working resolution when the frames can be read again (keyframe_image), else the
// keyframes' grid colours.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "fslam/base/trajectory.h"
#include "fslam/slam/point_cloud.h"
#include "fslam/slam/slam_system.h"

namespace fslam::slam {

// One world→camera pose [7] as the camera→world base::Rigid3d: inverted by geom::se3::inv in float64, then converted
// (the core boundary; the ground truth of a run takes the same way).
base::Rigid3d world_from_cam(const at::Tensor& cam_from_world);
// The camera→world trajectory of world→camera poses [7] and their stamps, as trajectory.txt holds it.
base::Trajectory world_from_cam_trajectory(const std::vector<double>& stamps,
                                           const std::vector<at::Tensor>& cam_from_world);
// Every frame of a run (trajectory.txt).
base::Trajectory world_from_cam_trajectory(const SlamResult& result);

struct SlamOutputFiles {
  std::vector<std::filesystem::path> written;
  int64_t cloud_points = 0;
};

// A keyframe's image [3, H, W] uint8 at the working resolution, by its frame index (a dataset sequence read again).
using KeyframeImageSource = std::function<at::Tensor(int64_t frame_index)>;

SlamOutputFiles write_slam_outputs(const std::filesystem::path& dir, const SlamResult& result,
                                   const PointCloudOptions& cloud = {}, const KeyframeImageSource& keyframe_image = {});

}  // namespace fslam::slam
