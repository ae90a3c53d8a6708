#include "fslam/train/losses.h"

#include <ATen/ATen.h>

#include <cmath>
#include <vector>

#include "fslam/device/host_read.h"
#include "fslam/device/upload.h"
#include "fslam/geom/projective.h"
#include "fslam/geom/se3.h"
#include "fslam/util/check.h"

namespace fslam::train {
namespace {

at::Tensor relative_poses(const at::Tensor& poses, const at::Tensor& ii, const at::Tensor& jj) {
  const at::Tensor ii_d = ii.to(poses.device()), jj_d = jj.to(poses.device());
  return geom::se3::mul(poses.index_select(1, jj_d), geom::se3::inv(poses.index_select(1, ii_d)));
}

}  // namespace

PoseLoss geodesic_pose_loss(const at::Tensor& gt_poses, const at::Tensor& est_poses, const at::Tensor& ii,
                            const at::Tensor& jj, LossMetrics metrics) {
  FSLAM_CHECK(gt_poses.sizes() == est_poses.sizes() && gt_poses.dim() == 3 && gt_poses.size(2) == 7,
              "pose loss: ground truth and estimate must both be [B, N, 7], got ", gt_poses.sizes(), " and ",
              est_poses.sizes());
  FSLAM_CHECK(ii.numel() > 0 && ii.sizes() == jj.sizes(), "pose loss needs a non-empty edge list");
  const at::Tensor gt_rel = relative_poses(gt_poses, ii, jj);
  const at::Tensor est_rel = relative_poses(est_poses, ii, jj);
  const at::Tensor error = geom::se3::log(geom::se3::mul(est_rel, geom::se3::inv(gt_rel)));
  const at::Tensor tau_norm = error.narrow(-1, 0, 3).norm(2, -1);
  const at::Tensor phi_norm = error.narrow(-1, 3, 3).norm(2, -1);
  PoseLoss out;
  out.loss = tau_norm.mean() + phi_norm.mean();
  if (metrics == LossMetrics::kSkip) return out;
  // Both means in one read (exact: a float32 value is a float64 value).
  const at::Tensor means = device::read_to_host(at::stack({phi_norm.mean(), tau_norm.mean()}).detach(), at::kDouble);
  out.rotation_error_deg = means[0].item<double>() * 180.0 / M_PI;
  out.translation_error = means[1].item<double>();
  return out;
}

at::Tensor residual_loss(const at::Tensor& target, const at::Tensor& coords, const at::Tensor& valid) {
  FSLAM_CHECK(target.sizes() == coords.sizes() && target.dim() == 5 && target.size(-1) == 2,
              "residual loss: target and coords must both be [B, E, h, w, 2], got ", target.sizes(), " and ",
              coords.sizes());
  FSLAM_CHECK(valid.dim() == 4 && valid.sizes() == target.sizes().slice(0, 4),
              "residual loss: valid must be [B, E, h, w], got ", valid.sizes());
  return (valid.to(target.scalar_type()).unsqueeze(-1) * (target - coords)).abs().mean();
}

FlowLoss flow_loss(const at::Tensor& gt_poses, const at::Tensor& gt_disps, const at::Tensor& est_poses,
                   const at::Tensor& est_disps, const at::Tensor& intrinsics, LossMetrics metrics) {
  FSLAM_CHECK(gt_disps.sizes() == est_disps.sizes() && gt_disps.dim() == 4,
              "flow loss: ground-truth and estimated inverse depths must both be [B, N, H, W], got ", gt_disps.sizes(),
              " and ", est_disps.sizes());
  const int64_t n = gt_disps.size(1);
  FSLAM_CHECK(n >= 2, "flow loss needs at least 2 frames");
  std::vector<int64_t> ii, jj;
  for (int64_t i = 0; i < n; ++i) {
    for (const int64_t j : {i - 1, i + 1}) {
      if (j >= 0 && j < n) {
        ii.push_back(i);
        jj.push_back(j);
      }
    }
  }
  // On the device once (asynchronously), not copied by each op that needs them there.
  const at::Tensor ii_t = device::upload(at::tensor(ii, at::kLong), gt_disps.device());
  const at::Tensor jj_t = device::upload(at::tensor(jj, at::kLong), gt_disps.device());
  // Ground-truth inverse depth 0 marks a missing measurement here, not a point at infinity.
  const at::Tensor gt_disps_safe = gt_disps.clamp_min(0);
  const geom::EdgeProjection truth =
      geom::project_edges(gt_poses, gt_disps_safe, intrinsics, ii_t, jj_t, /*with_jacobians=*/false);
  const geom::EdgeProjection estimate =
      geom::project_edges(est_poses, est_disps, intrinsics, ii_t, jj_t, /*with_jacobians=*/false);
  const at::Tensor has_depth = gt_disps.index_select(1, ii_t) > 0;
  const at::Tensor valid = (truth.in_front & estimate.in_front & has_depth).to(est_disps.scalar_type());
  const at::Tensor epe = (estimate.coords - truth.coords.detach()).norm(2, -1);
  FlowLoss out;
  out.loss = (valid * epe).mean();
  if (metrics == LossMetrics::kSkip) return out;
  // The errors and their mask in one read; the selection runs on the host (on a GPU, masked_select would wait for
  // the device to size its result: a second synchronisation).
  const at::Tensor host =
      device::read_to_host(at::stack({epe.detach(), valid.to(epe.scalar_type())}), epe.scalar_type());
  const at::Tensor selected = host[0].masked_select(host[1] > 0.5);
  out.epe = selected.numel() > 0 ? selected.mean().item<double>() : 0.0;
  out.within_1px = selected.numel() > 0 ? (selected < 1.0).to(at::kDouble).mean().item<double>() : 0.0;
  return out;
}

GridFlowTruth grid_flow_truth(const at::Tensor& gt_poses, const at::Tensor& gt_disps, const at::Tensor& grid_intrinsics,
                              const at::Tensor& ii, const at::Tensor& jj) {
  FSLAM_CHECK(gt_disps.dim() == 4 && gt_disps.size(2) % 8 == 0 && gt_disps.size(3) % 8 == 0,
              "grid flow truth: ground-truth inverse depth must be [B, N, H, W] with H and W multiples of 8, got ",
              gt_disps.sizes());
  const at::Tensor grid_disps = gt_disps.slice(2, 0, at::indexing::None, 8).slice(3, 0, at::indexing::None, 8);
  const at::Tensor ii_d = ii.to(gt_disps.device()), jj_d = jj.to(gt_disps.device());
  const geom::EdgeProjection truth = geom::project_edges(gt_poses, grid_disps.clamp_min(0).contiguous(),
                                                         grid_intrinsics, ii_d, jj_d, /*with_jacobians=*/false);
  GridFlowTruth out;
  out.coords = truth.coords.detach();
  out.valid = (truth.in_front & (grid_disps.index_select(1, ii_d) > 0)).to(gt_disps.scalar_type());
  return out;
}

at::Tensor target_flow_loss(const at::Tensor& target, const GridFlowTruth& truth) {
  FSLAM_CHECK(target.sizes() == truth.coords.sizes(), "target loss: target must be ", truth.coords.sizes(),
              " as the ground truth's grid coordinates, got ", target.sizes());
  return (truth.valid * (target - truth.coords).norm(2, -1)).mean();
}

}  // namespace fslam::train
