#include "fslam/slam/slam_outputs.h"

#include <ATen/ATen.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "fslam/base/atomic_file.h"
#include "fslam/base/run_folder.h"
#include "fslam/base/run_stats_file.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/geom/se3.h"
#include "fslam/io/depth_image.h"
#include "fslam/io/npy.h"
#include "fslam/io/ply.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace fs = std::filesystem;

base::Rigid3d world_from_cam(const at::Tensor& cam_from_world) {
  const at::Tensor inverse = geom::se3::inv(cam_from_world.to(at::kCPU, at::kDouble).view({7})).contiguous();
  const double* v = inverse.data_ptr<double>();
  return base::Rigid3d::from_array({v[0], v[1], v[2], v[3], v[4], v[5], v[6]});
}

base::Trajectory world_from_cam_trajectory(const std::vector<double>& stamps,
                                           const std::vector<at::Tensor>& cam_from_world) {
  FSLAM_CHECK(stamps.size() == cam_from_world.size(), "world_from_cam_trajectory: ", stamps.size(), " stamps for ",
              cam_from_world.size(), " poses");
  base::Trajectory trajectory;
  for (size_t k = 0; k < stamps.size(); ++k) trajectory.push_back(stamps[k], world_from_cam(cam_from_world[k]));
  return trajectory;
}

base::Trajectory world_from_cam_trajectory(const SlamResult& result) {
  std::vector<double> stamps;
  std::vector<at::Tensor> poses;
  for (const FramePose& p : result.frames) {
    stamps.push_back(p.timestamp);
    poses.push_back(p.cam_from_world);
  }
  return world_from_cam_trajectory(stamps, poses);
}

namespace {

// colour [3, h, w] uint8 RGB → an RGB PNG.
void write_colour_png(const fs::path& path, const at::Tensor& colour) {
  const at::Tensor hwc = colour.to(at::kCPU, at::kByte).permute({1, 2, 0}).contiguous();
  const cv::Mat rgb(static_cast<int>(hwc.size(0)), static_cast<int>(hwc.size(1)), CV_8UC3, hwc.data_ptr<uint8_t>());
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uchar> png;
  FSLAM_CHECK(cv::imencode(".png", bgr, png), "cannot encode the keyframe image ", path.string(), " as PNG");
  base::write_file_atomic(path, std::string(png.begin(), png.end()));
}

// keyframes/cameras.txt's line at the working resolution: the grid's intrinsics and size times 8.
base::KeyframeCamera working_camera(const SlamKeyframe& k) {
  const at::Tensor grid = k.intrinsics.to(at::kCPU, at::kDouble).contiguous();
  const double* g = grid.data_ptr<double>();
  return {k.frame_index, 8 * g[0], 8 * g[1], 8 * g[2], 8 * g[3], 8 * k.disp.size(1), 8 * k.disp.size(0)};
}

// tracking.csv (base/run_folder.h): one row per tracked frame; an empty distance where no redundancy test ran.
std::string format_tracking(const std::vector<TrackedFrame>& tracked) {
  std::ostringstream out;
  out << "frame_index,motion,keyframe,removed,redundancy_distance\n";
  out.precision(9);
  for (const TrackedFrame& f : tracked) {
    out << f.frame_index << ',' << f.motion << ',' << (f.keyframe ? 1 : 0) << ',' << (f.removed ? 1 : 0) << ',';
    if (!std::isnan(f.redundancy_distance)) out << f.redundancy_distance;
    out << '\n';
  }
  return out.str();
}

}  // namespace

SlamOutputFiles write_slam_outputs(const fs::path& dir, const SlamResult& result, const PointCloudOptions& cloud,
                                   const KeyframeImageSource& keyframe_image) {
  SlamOutputFiles files;
  const base::RunFolder folder(dir);
  folder.prepare();
  auto write_text = [&](const fs::path& path, const std::string& text) {
    base::write_file_atomic(path, text);
    files.written.push_back(path);
  };
  write_text(folder.trajectory(), base::format_tum_trajectory(world_from_cam_trajectory(result)));
  std::vector<double> stamps;
  std::vector<at::Tensor> poses;
  for (const SlamKeyframe& k : result.keyframes) {
    stamps.push_back(k.timestamp);
    poses.push_back(k.cam_from_world);
  }
  write_text(folder.keyframe_poses(), base::format_tum_trajectory(world_from_cam_trajectory(stamps, poses)));
  for (const SlamKeyframe& k : result.keyframes) {
    const fs::path npy = folder.inverse_depth(k.frame_index);
    const fs::path png = folder.depth_image(k.frame_index);
    io::write_npy(npy, k.disp.to(at::kFloat).contiguous());
    io::write_inverse_depth_png(png, k.disp);
    files.written.push_back(npy);
    files.written.push_back(png);
    const fs::path image = folder.keyframe_image(k.frame_index);
    write_colour_png(image, keyframe_image ? keyframe_image(k.frame_index) : k.colour);
    files.written.push_back(image);
  }
  std::vector<base::KeyframeCamera> cameras;
  for (const SlamKeyframe& k : result.keyframes) cameras.push_back(working_camera(k));
  write_text(folder.cameras(), base::format_keyframe_cameras(cameras));
  if (result.keyframes.size() >= 2) {
    std::vector<at::Tensor> poses, disps, intrinsics, colours;
    for (const SlamKeyframe& k : result.keyframes) {
      poses.push_back(k.cam_from_world.to(at::kFloat));
      disps.push_back(k.disp);
      intrinsics.push_back(k.intrinsics);
      colours.push_back(k.colour);
    }
    const PointCloud map =
        filtered_point_cloud(at::stack(poses), at::stack(disps), at::stack(intrinsics), at::stack(colours), cloud);
    io::write_ply(folder.cloud(), map.points, map.colors);
    files.written.push_back(folder.cloud());
    files.cloud_points = map.points.size(0);
  }
  write_text(folder.tracking(), format_tracking(result.tracked));
  base::write_run_stats(folder.stats(), result.stats);
  return files;
}

}  // namespace fslam::slam
