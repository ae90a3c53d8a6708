// Writing a SLAM run's results into an output directory, every file atomically:
//   trajectory.txt   every frame, TUM (t tx ty tz qx qy qz qw), camera→world
//   keyframes.txt    the keyframes, TUM, camera→world
//   depth/NNNNNN.npy keyframe inverse depth on the grid [h, w] float32 (NNNNNN: the keyframe's frame index)
//   depth/NNNNNN.png the same, colourised (io/depth_image.h)
//   keyframes/NNNNNN.png  the keyframe's image, RGB (what the viewer and the map exports show): at the working
//                         resolution when the frames can be read again (keyframe_image), else its grid colour
//   keyframes/cameras.txt "frame_index fx fy cx cy width height" per keyframe, in keyframes.txt's order: the pinhole
//                         intrinsics at the working resolution (the grid's times 8; pixel centres at integers)
//   cloud.ply        keyframe points that agree across neighbouring keyframes, coloured (point_cloud.h)
//   stats.json       base::write_run_stats (base/run_stats_file.h)
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "fslam/base/trajectory.h"
#include "fslam/slam/point_cloud.h"
#include "fslam/slam/slam_system.h"

namespace fslam::slam {

// The camera→world trajectory of world→camera poses [7] (float64) and their stamps, as trajectory.txt holds it:
// inverted by geom::se3::inv, then converted to base::Rigid3d (the core boundary).
base::Trajectory world_from_cam_trajectory(const std::vector<double>& stamps,
                                           const std::vector<at::Tensor>& cam_from_world);

struct SlamOutputFiles {
  std::vector<std::filesystem::path> written;
  int64_t cloud_points = 0;
};

// A keyframe's image [3, H, W] uint8 at the working resolution, by its frame index (a dataset sequence read again).
using KeyframeImageSource = std::function<at::Tensor(int64_t frame_index)>;

SlamOutputFiles write_slam_outputs(const std::filesystem::path& dir, const SlamResult& result,
                                   const PointCloudOptions& cloud = {}, const KeyframeImageSource& keyframe_image = {});

}  // namespace fslam::slam
