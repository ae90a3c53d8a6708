// Test sequences with exact ground truth for the SLAM tests: SynthScene renders (image, depth) along camera paths
// built here (a closed loop and a pure rotation segment), as data::Frames with poses and depth.
#pragma once

#include <ATen/ATen.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <vector>

#include "fslam/data/frame.h"
#include "fslam/data/synth.h"
#include "fslam/slam/slam_system.h"

namespace fslam::slam::testing {

struct LoopPathOptions {
  int64_t loop_frames = 60;          // one full circle, ending where it started
  int64_t rotation_frames = 0;       // then a pure rotation (yaw out and back) at the start position
  double radius = 0.3;               // metres
  double rotation_amplitude = 0.35;  // radians of the pure rotation's yaw swing
  int64_t height = 96, width = 128;
};

// Camera poses (cam_from_world): the scene's own frame-0 camera moved along a horizontal circle (the viewing
// direction swings gently), then rotated in place.
inline std::vector<base::Rigid3d> loop_path(const data::SynthScene& scene, const LoopPathOptions& o) {
  const base::Rigid3d p0 = scene.cam_from_world(0);
  const Eigen::Matrix3d world_from_cam0 = p0.rotation.toRotationMatrix().transpose();
  const Eigen::Vector3d centre0 = -(world_from_cam0 * p0.translation);
  std::vector<base::Rigid3d> poses;
  auto push = [&](const Eigen::Vector3d& centre, double yaw) {
    // Yaw about the world's vertical (y, down) axis.
    const Eigen::Matrix3d world_from_cam =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix() * world_from_cam0;
    const Eigen::Matrix3d r = world_from_cam.transpose();
    const Eigen::Vector3d t = -(r * centre);
    poses.push_back(base::Rigid3d(Eigen::Quaterniond(r), t));
  };
  const double two_pi = 2 * M_PI;
  for (int64_t f = 0; f < o.loop_frames; ++f) {
    const double a = two_pi * f / o.loop_frames;
    const Eigen::Vector3d offset(o.radius * std::sin(a), 0.05 * std::sin(2 * a), o.radius * (1 - std::cos(a)));
    push(centre0 + offset, 0.15 * std::sin(a));
  }
  for (int64_t f = 0; f < o.rotation_frames; ++f) {
    push(centre0, o.rotation_amplitude * std::sin(two_pi * (f + 1) / o.rotation_frames));
  }
  return poses;
}

inline data::SynthOptions scene_options(const LoopPathOptions& o) {
  data::SynthOptions s;
  s.width = o.width;
  s.height = o.height;
  s.intrinsics = {0.8 * o.width, 0.8 * o.width, (o.width - 1) / 2.0, (o.height - 1) / 2.0};
  s.frames = 1;
  s.exposure_variation = 0;
  return s;
}

inline data::Frame render_frame(const data::SynthScene& scene, const data::SynthOptions& s, const base::Rigid3d& pose,
                                int64_t index) {
  const data::SynthView view = scene.render_pose(pose, 1.0);
  data::Frame frame;
  frame.index = index;
  frame.source_index = index;
  frame.timestamp = index / 30.0;
  frame.image = view.image;
  frame.intrinsics = at::tensor({s.intrinsics[0], s.intrinsics[1], s.intrinsics[2], s.intrinsics[3]}, at::kDouble);
  const std::array<double, 7> p = pose.to_array();  // the core's [7] layout
  frame.cam_from_world = at::tensor(std::vector<double>(p.begin(), p.end()), at::kDouble);
  frame.depth = view.depth;
  return frame;
}

// The first `count` frames of a small rendered loop at 64×64 (the network-source tests).
inline std::vector<data::Frame> small_loop_frames(int64_t count) {
  LoopPathOptions path;
  path.loop_frames = count;
  path.height = 64;
  path.width = 64;
  const data::SynthOptions s = scene_options(path);
  const data::SynthScene scene(s, 0);
  const auto poses = loop_path(scene, path);
  std::vector<data::Frame> frames;
  for (size_t f = 0; f < poses.size(); ++f) frames.push_back(render_frame(scene, s, poses[f], f));
  return frames;
}

// Camera centres (world) of world→camera poses [7].
inline Eigen::Vector3d centre_of(const at::Tensor& cam_from_world) {
  const at::Tensor p = cam_from_world.to(at::kDouble).contiguous();
  const double* v = p.data_ptr<double>();
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  return -(q.normalized().toRotationMatrix().transpose() * Eigen::Vector3d(v[0], v[1], v[2]));
}
inline Eigen::Vector3d centre_of(const base::Rigid3d& cam_from_world) {
  const std::array<double, 7> p = cam_from_world.to_array();
  return centre_of(at::tensor(std::vector<double>(p.begin(), p.end()), at::kDouble));
}

struct AteSummary {
  double rmse = 0;
  double path_length = 0;
  double scale = 0;
};

// Sim(3) ATE (Umeyama 1991, as evo -as) of the estimated frame poses against the ground truth, paired by frame
// index: the similarity minimising Σ‖ref − (s·R·est + t)‖², then the RMSE of the residuals.
inline AteSummary sim3_ate(const std::vector<FramePose>& estimate, const std::vector<base::Rigid3d>& truth) {
  const Eigen::Index n = static_cast<Eigen::Index>(estimate.size());
  Eigen::Matrix3Xd est(3, n), ref(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    est.col(k) = centre_of(estimate[k].cam_from_world);
    ref.col(k) = centre_of(truth.at(estimate[k].frame_index));
  }
  const Eigen::Vector3d mu_est = est.rowwise().mean(), mu_ref = ref.rowwise().mean();
  const Eigen::Matrix3Xd est_c = est.colwise() - mu_est, ref_c = ref.colwise() - mu_ref;
  const double var_est = est_c.squaredNorm() / n;
  const Eigen::Matrix3d cov = ref_c * est_c.transpose() / n;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d flip = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) flip(2, 2) = -1;
  const Eigen::Matrix3d rotation = svd.matrixU() * flip * svd.matrixV().transpose();
  const double scale = (svd.singularValues().asDiagonal() * flip).trace() / var_est;
  const Eigen::Vector3d translation = mu_ref - scale * rotation * mu_est;
  AteSummary out;
  double sum = 0;
  for (Eigen::Index k = 0; k < n; ++k)
    sum += (ref.col(k) - (scale * rotation * est.col(k) + translation)).squaredNorm();
  out.rmse = std::sqrt(sum / n);
  for (size_t k = 1; k < truth.size(); ++k) out.path_length += (centre_of(truth[k]) - centre_of(truth[k - 1])).norm();
  out.scale = scale;
  return out;
}

}  // namespace fslam::slam::testing
