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
