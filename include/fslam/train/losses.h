// Training losses (DROID-SLAM's, DESIGN.md §4 train/). Poses are world→camera [B, N, 7]; edges ii → jj.
//
// pose:     for every edge, the relative-pose error d = Log(T̂_ji · T_ji⁻¹) (T_ji = T_j·T_i⁻¹, estimate T̂),
//           loss = mean_e ‖τ(d)‖ + mean_e ‖φ(d)‖ (translation units + radians; no scale fit, as DROID-SLAM trains);
// residual: mean |target − π(T̂_ji·π⁻¹(u_i, d̂_i))| over every pixel and both coordinates, invalid pixels 0;
// flow:     for the edges |i − j| = 1 at full resolution, mean over pixels of v·‖û_j − u_j‖ with u_j induced by the
//           ground truth, û_j by the estimate, v = valid in both and ground-truth inverse depth > 0;
// target:   for every graph edge on the 1/8 grid, mean over pixels of v·‖target − u_j‖ with u_j induced by the ground
//           truth, v = in front of camera j and ground-truth inverse depth > 0: the update's flow supervised directly
//           (RAFT's sequence loss), not one of DROID-SLAM's losses (docs/training.md "The target loss").
#pragma once

#include <ATen/core/Tensor.h>

#include <limits>

namespace fslam::train {

// Whether a loss also reads its metrics (the doubles of PoseLoss, FlowLoss) back to the host: a synchronisation each
// on a GPU, so the trainer reads them at the last iteration only. Skipped metrics are NaN; the loss is the same.
enum class LossMetrics { kRead, kSkip };

struct PoseLoss {
  at::Tensor loss;                                                       // scalar
  double rotation_error_deg = std::numeric_limits<double>::quiet_NaN();  // mean over edges
  double translation_error = std::numeric_limits<double>::quiet_NaN();   // mean over edges
};
PoseLoss geodesic_pose_loss(const at::Tensor& gt_poses, const at::Tensor& est_poses, const at::Tensor& ii,
                            const at::Tensor& jj, LossMetrics metrics = LossMetrics::kRead);

// target, coords [B, E, h, w, 2]; valid [B, E, h, w] (bool or float).
at::Tensor residual_loss(const at::Tensor& target, const at::Tensor& coords, const at::Tensor& valid);

struct FlowLoss {
  at::Tensor loss;                                               // scalar
  double epe = std::numeric_limits<double>::quiet_NaN();         // mean end-point error over the valid pixels (px)
  double within_1px = std::numeric_limits<double>::quiet_NaN();  // fraction of valid pixels with error < 1 px
};
// gt_disps / est_disps [B, N, H, W] at full resolution; intrinsics [B, N, 4] at full resolution.
FlowLoss flow_loss(const at::Tensor& gt_poses, const at::Tensor& gt_disps, const at::Tensor& est_poses,
                   const at::Tensor& est_disps, const at::Tensor& intrinsics, LossMetrics metrics = LossMetrics::kRead);

// The ground truth's coordinates on the grid for the graph's edges: grid pixel (x, y) is the ray of full-resolution
// pixel (8x, 8y) under grid_intrinsics = intrinsics / 8, so its inverse depth is gt_disps[..., 8y, 8x].
struct GridFlowTruth {
  at::Tensor coords;  // [B, E, h, w, 2] in frame j, grid pixels
  at::Tensor valid;   // [B, E, h, w] float: in front of camera j and with ground-truth depth
};
// gt_disps [B, N, H, W] at full resolution (0 = missing), H and W multiples of 8; grid_intrinsics [B, N, 4].
GridFlowTruth grid_flow_truth(const at::Tensor& gt_poses, const at::Tensor& gt_disps, const at::Tensor& grid_intrinsics,
                              const at::Tensor& ii, const at::Tensor& jj);

// target [B, E, h, w, 2], the sizes of truth.coords.
at::Tensor target_flow_loss(const at::Tensor& target, const GridFlowTruth& truth);

}  // namespace fslam::train
