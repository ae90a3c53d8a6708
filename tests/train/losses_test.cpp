#include "fslam/train/losses.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fslam/geom/se3.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::train {
namespace {

at::Tensor poses_along_x(int64_t n) {
  at::Tensor xi = at::zeros({1, n, 6}, at::kDouble);
  xi.select(2, 0).copy_(0.1 * at::arange(n, at::kDouble));
  return geom::se3::exp(xi);
}

TEST(PoseLoss, ZeroAtTheTruthAndTheKnownValueOfATranslationError) {
  const at::Tensor gt = poses_along_x(3);
  const at::Tensor ii = at::tensor({0, 1}, at::kLong), jj = at::tensor({1, 2}, at::kLong);
  EXPECT_LT(geodesic_pose_loss(gt, gt, ii, jj).loss.item<double>(), 1e-12);
  // Move pose 2 by 0.05 along z (no rotation): edge (1, 2) has a pure translation error of 0.05, edge (0, 1) none.
  at::Tensor est = gt.clone();
  est[0][2][2] += 0.05;
  const PoseLoss loss = geodesic_pose_loss(gt, est, ii, jj);
  EXPECT_NEAR(loss.loss.item<double>(), 0.025, 1e-12);
  EXPECT_NEAR(loss.translation_error, 0.025, 1e-12);
  EXPECT_NEAR(loss.rotation_error_deg, 0.0, 1e-10);
}

TEST(PoseLoss, RotationErrorInRadiansAndDegrees) {
  const at::Tensor gt = poses_along_x(2);
  at::Tensor delta = at::zeros({1, 2, 6}, at::kDouble);
  delta[0][1][4] = 0.02;  // 0.02 rad about y, applied to the target frame
  const at::Tensor est = geom::se3::retr(gt, delta);
  const PoseLoss loss = geodesic_pose_loss(gt, est, at::tensor({0}, at::kLong), at::tensor({1}, at::kLong));
  EXPECT_NEAR(loss.rotation_error_deg, 0.02 * 180 / M_PI, 1e-9);
  EXPECT_NEAR(loss.loss.item<double>(), 0.02, 1e-9);  // left perturbation: Log(Exp(δ)·T·T⁻¹) = δ
}

TEST(PoseLoss, GradientMatchesFiniteDifferences) {
  const at::Tensor gt = poses_along_x(3);
  at::Tensor delta = 0.05 * at::randn({1, 3, 6}, at::kDouble);
  const at::Tensor ii = at::tensor({0, 1, 2}, at::kLong), jj = at::tensor({1, 2, 0}, at::kLong);
  auto f = [&](const at::Tensor& d) { return geodesic_pose_loss(gt, geom::se3::retr(gt, d), ii, jj).loss; };
  EXPECT_LT(testing::relative_error(testing::autograd_jacobian(f, delta), testing::numeric_jacobian(f, delta)), 1e-6);
}

TEST(ResidualLoss, MeanAbsoluteOverAllEntriesWithInvalidAsZero) {
  const at::Tensor coords = at::zeros({1, 1, 2, 2, 2}, at::kDouble);
  at::Tensor target = at::zeros_like(coords);
  target[0][0][0][0][0] = 2.0;
  target[0][0][1][1][1] = -4.0;
  at::Tensor valid = at::ones({1, 1, 2, 2}, at::kBool);
  EXPECT_DOUBLE_EQ(residual_loss(target, coords, valid).item<double>(), 6.0 / 8.0);
  valid[0][0][1][1] = false;
  EXPECT_DOUBLE_EQ(residual_loss(target, coords, valid).item<double>(), 2.0 / 8.0);
  EXPECT_THROW(residual_loss(target, coords, valid.squeeze(0)), fslam::Error);
}

TEST(FlowLoss, ZeroAtTheTruthAndPositiveOtherwise) {
  const at::Tensor gt = poses_along_x(3);
  const at::Tensor disps = 0.5 + at::rand({1, 3, 16, 24}, at::kDouble);
  const at::Tensor intrinsics = at::tensor({20.0, 20.0, 11.5, 7.5}, at::kDouble).repeat({1, 3, 1});
  const FlowLoss exact = flow_loss(gt, disps, gt, disps, intrinsics);
  EXPECT_LT(exact.loss.item<double>(), 1e-12);
  EXPECT_DOUBLE_EQ(exact.within_1px, 1.0);
  const FlowLoss off = flow_loss(gt, disps, gt, 1.2 * disps, intrinsics);
  EXPECT_GT(off.loss.item<double>(), 0.0);
  EXPECT_GT(off.epe, 0.0);
  // Pixels without ground-truth depth do not count.
  const FlowLoss none = flow_loss(gt, at::zeros_like(disps), gt, 1.2 * disps, intrinsics);
  EXPECT_DOUBLE_EQ(none.loss.item<double>(), 0.0);
}

// A translation t along x with inverse depth d everywhere moves every grid pixel by f·t·d along x (f the grid focal
// length): the ground truth's grid coordinates, from the full-resolution inverse depth at pixels (8x, 8y).
TEST(TargetFlowLoss, GridTruthIsTheTranslationsFlowAndTheLossItsMeanError) {
  const at::Tensor poses = poses_along_x(2);  // world→camera: a point's coordinates in camera 1 are 0.1 further along x
  at::Tensor disps = at::full({1, 2, 16, 24}, 0.5, at::kDouble);
  disps[0][0][8][16] = 0.0;       // full-resolution pixel (16, 8): grid pixel (2, 1) of frame 0 has no depth
  disps.select(2, 9).fill_(7.0);  // rows between the grid's rays are never read
  const at::Tensor grid_intrinsics = at::tensor({2.5, 2.5, 1.4, 0.9}, at::kDouble).repeat({1, 2, 1});
  const at::Tensor ii = at::tensor({0, 1}, at::kLong), jj = at::tensor({1, 0}, at::kLong);
  const GridFlowTruth truth = grid_flow_truth(poses, disps, grid_intrinsics, ii, jj);
  ASSERT_EQ(truth.coords.sizes(), (at::IntArrayRef{1, 2, 2, 3, 2}));
  const at::Tensor grid = at::stack(at::meshgrid({at::arange(3, at::kDouble), at::arange(2, at::kDouble)}, "xy"), -1);
  // Edge 0 → 1: x' = x + f·t·d with t = 0.1 (d = 0 at the pixel without depth: a point at infinity stays); edge
  // 1 → 0 the opposite.
  at::Tensor shift = at::full({2, 3}, 2.5 * 0.1 * 0.5, at::kDouble);
  EXPECT_TRUE(at::allclose(truth.coords[0][1].select(-1, 0), grid.select(-1, 0) - shift, 1e-12, 1e-12));
  shift[1][2] = 0.0;
  EXPECT_TRUE(at::allclose(truth.coords[0][0].select(-1, 0), grid.select(-1, 0) + shift, 1e-12, 1e-12));
  EXPECT_TRUE(at::allclose(truth.coords.select(-1, 1), grid.select(-1, 1).expand({1, 2, 2, 3}), 1e-12, 1e-12));
  EXPECT_DOUBLE_EQ(truth.valid.sum().item<double>(), 11.0);
  EXPECT_DOUBLE_EQ(truth.valid[0][0][1][2].item<double>(), 0.0);

  // Each valid pixel 0.3 off along y, the pixel without depth 5 off: the mean counts it as 0.
  at::Tensor target = truth.coords.clone();
  target.select(-1, 1).add_(0.3);
  target[0][0][1][2][0] += 5.0;
  EXPECT_NEAR(target_flow_loss(target, truth).item<double>(), 11.0 * 0.3 / 12.0, 1e-12);
  EXPECT_THROW(target_flow_loss(target.narrow(1, 0, 1), truth), fslam::Error);
  EXPECT_THROW(grid_flow_truth(poses, disps.narrow(2, 0, 12), grid_intrinsics, ii, jj), fslam::Error);
}

TEST(TargetFlowLoss, GradientMatchesFiniteDifferences) {
  const at::Tensor poses = poses_along_x(3);
  const at::Tensor disps = 0.5 + at::rand({1, 3, 16, 24}, at::kDouble);
  const at::Tensor grid_intrinsics = at::tensor({2.5, 2.5, 1.4, 0.9}, at::kDouble).repeat({1, 3, 1});
  const at::Tensor ii = at::tensor({0, 1, 2}, at::kLong), jj = at::tensor({1, 2, 0}, at::kLong);
  const GridFlowTruth truth = grid_flow_truth(poses, disps, grid_intrinsics, ii, jj);
  const at::Tensor target = truth.coords + 0.2 * at::randn_like(truth.coords);
  auto f = [&](const at::Tensor& t) { return target_flow_loss(t, truth); };
  EXPECT_LT(testing::relative_error(testing::autograd_jacobian(f, target), testing::numeric_jacobian(f, target)), 1e-6);
}

// The trainer's iterations before the last skip the metrics (a host read each on a GPU): the same loss, bit for bit,
// and metrics that say they were not read.
TEST(LossMetrics, SkippedMetricsAreNaNAndLeaveTheLossAsItIs) {
  const at::Tensor gt = poses_along_x(3);
  const at::Tensor est = geom::se3::retr(gt, 0.02 * at::randn({1, 3, 6}, at::kDouble));
  const at::Tensor ii = at::tensor({0, 1}, at::kLong), jj = at::tensor({1, 2}, at::kLong);
  const PoseLoss read = geodesic_pose_loss(gt, est, ii, jj);
  const PoseLoss skipped = geodesic_pose_loss(gt, est, ii, jj, LossMetrics::kSkip);
  EXPECT_TRUE(at::equal(read.loss, skipped.loss));
  EXPECT_GT(read.rotation_error_deg, 0.0);
  EXPECT_TRUE(std::isnan(skipped.rotation_error_deg) && std::isnan(skipped.translation_error));

  const at::Tensor disps = 0.5 + at::rand({1, 3, 16, 24}, at::kDouble);
  const at::Tensor intrinsics = at::tensor({20.0, 20.0, 11.5, 7.5}, at::kDouble).repeat({1, 3, 1});
  const FlowLoss flow_read = flow_loss(gt, disps, est, 1.1 * disps, intrinsics);
  const FlowLoss flow_skipped = flow_loss(gt, disps, est, 1.1 * disps, intrinsics, LossMetrics::kSkip);
  EXPECT_TRUE(at::equal(flow_read.loss, flow_skipped.loss));
  EXPECT_GT(flow_read.epe, 0.0);
  EXPECT_TRUE(std::isnan(flow_skipped.epe) && std::isnan(flow_skipped.within_1px));
}

}  // namespace
}  // namespace fslam::train
