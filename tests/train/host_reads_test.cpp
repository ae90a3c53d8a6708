// The device→host reads (fslam/device/host_read.h, the counter behind slam::host_syncs()) of one BA call, one network
// update and one training step, counted on the CPU as a GPU run makes them. Each expected count is derived from the
// code in a comment (docs/slam_gpu.md lists them), so a new read through the helper fails the test until the count
// and the docs are updated. A read that bypasses the helper (a bare .item() or .cpu() on a device tensor) is not
// seen here: the core makes none.
#include <ATen/ATen.h>
#include <c10/core/GradMode.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "fslam/ba/bundle_adjustment.h"
#include "fslam/corr/corr_block.h"
#include "fslam/device/host_read.h"
#include "fslam/geom/projective.h"
#include "fslam/geom/se3.h"
#include "fslam/net/hybrid_flow_net.h"
#include "fslam/train/trainer.h"
#include "synth_clip.h"
#include "trainer_test_support.h"

namespace fslam::train {
namespace {

constexpr int64_t kFrames = 4, kGridHeight = 8, kGridWidth = 8;

// Edges 1 ≤ |i − j| ≤ 2, both directions: 10 edges for 4 frames.
std::pair<at::Tensor, at::Tensor> band_graph() {
  std::vector<int64_t> ii, jj;
  for (int64_t i = 0; i < kFrames; ++i) {
    for (int64_t j = 0; j < kFrames; ++j) {
      if (i != j && std::abs(i - j) <= 2) {
        ii.push_back(i);
        jj.push_back(j);
      }
    }
  }
  return {at::tensor(ii, at::kLong), at::tensor(jj, at::kLong)};
}

at::Tensor poses_along_x() {
  at::Tensor xi = at::zeros({1, kFrames, 6});
  xi.select(2, 0).copy_(0.05 * at::arange(kFrames, at::kFloat));
  return geom::se3::exp(xi);
}

at::Tensor grid_intrinsics() {
  return at::tensor({8.0f, 8.0f, 3.5f, 3.5f}).repeat({1, kFrames, 1});
}

// Targets of the true depths seen from slightly moved poses, so that the BA has something to solve.
ba::BaProblem small_problem() {
  at::manual_seed(3);
  const auto [ii, jj] = band_graph();
  const at::Tensor true_poses = poses_along_x();
  const at::Tensor true_disps = 0.5 + 0.5 * at::rand({1, kFrames, kGridHeight, kGridWidth});
  ba::BaProblem problem;
  problem.intrinsics = grid_intrinsics();
  problem.ii = ii;
  problem.jj = jj;
  problem.target = geom::project_edges(true_poses, true_disps, problem.intrinsics, ii, jj, false).coords;
  problem.weight = at::ones_like(problem.target);
  problem.poses = geom::se3::retr(true_poses, 0.01 * at::randn({1, kFrames, 6}));
  problem.disps = true_disps * 1.1;
  problem.eta = at::full_like(problem.disps, 0.01);
  return problem;
}

// bundle_adjust reads, per call: both edge lists once (make_layout) and the summary of all steps once; per step,
// implementation torch: whether a factorisation failed (solve_dense); implementation fused: the edge lists
// (linearize_fused), the poses and the intrinsics (edge_geometry), the reduced system (solve_sparse).
TEST(HostReads, ABaCallReadsItsEdgesAndSummaryOnceAndOneOrFourTimesPerStep) {
  const ba::BaProblem problem = small_problem();
  ba::BaOptions options;
  options.steps = 3;
  options.fixed_poses = 1;
  at::NoGradGuard no_grad;  // the fused implementation is not differentiable
  for (const auto& [implementation, per_step] :
       {std::pair{ba::Implementation::kTorch, 1}, std::pair{ba::Implementation::kFused, 4}}) {
    options.implementation = implementation;
    const int64_t before = device::host_reads();
    const ba::BaResult result = ba::bundle_adjust(problem, options);
    EXPECT_EQ(device::host_reads() - before, 2 + per_step * options.steps) << ba::implementation_name(implementation);
    ASSERT_EQ(result.summary.cost.size(), 3u);
    EXPECT_EQ(result.summary.failed_steps, 0);
    EXPECT_LT(result.summary.cost.back(), result.summary.cost.front()) << ba::implementation_name(implementation);
  }
}

// HybridFlowNet::step reads the source frames of its edges once (the update operator's per-frame averaging) and
// then makes its BA call (the default: torch, 2 steps, so 2 + 2 reads): 5. The projection, correlation and BA
// argument checks are asserted on a GPU (device::check_values), the reliability masks stay on the device.
TEST(HostReads, ANetworkUpdateReadsItsSourceFramesOnceAndWhatItsBaCallReads) {
  at::manual_seed(0);
  net::HybridFlowNet network;
  const auto [ii, jj] = band_graph();
  const at::Tensor images = at::randint(0, 256, {1, kFrames, 3, 8 * kGridHeight, 8 * kGridWidth}, at::kByte);
  const net::FrameFeatures features = network->encode(images);
  const corr::CorrBlock correlation(features.descriptor, ii, jj);
  net::GraphState state;
  state.poses = poses_along_x();
  state.disps = at::ones({1, kFrames, kGridHeight, kGridWidth});
  state.intrinsics = grid_intrinsics();
  state.ii = ii;
  state.jj = jj;
  ASSERT_EQ(network->options().ba.implementation, ba::Implementation::kTorch);
  ASSERT_EQ(network->options().ba.steps, 2);
  for (int update = 0; update < 2; ++update) {  // new edges, then edges with their GRU state and mask
    const int64_t before = device::host_reads();
    const net::StepOutput out = network->step(state, correlation, features);
    EXPECT_EQ(device::host_reads() - before, 1 + (2 + 2)) << "update " << update;
    EXPECT_EQ(out.ba_summary.steps, 2);
    EXPECT_TRUE(at::isfinite(state.poses).all().item<bool>());
  }
}

// Trainer::train_step with 2 iterations and no restart (one run): per iteration the network update's 5 reads (the
// training BA is torch with 2 steps); at the last iteration the pose metrics (1) and the flow metrics (1); the run's
// four loss values (1); the gradients' finiteness (1). The gradient clip reads nothing (Trainer's own clip; LibTorch's
// clip_grad_norm_ reads the total norm back). 2 * 5 + 2 + 1 + 1 = 14.
TEST(HostReads, ATrainingStepReadsPerIterationItsUpdateAndOncePerRunItsLossesAndMetrics) {
  trainer_testing::SynthClipOptions clip;
  clip.width = 64;
  clip.height = 64;
  clip.frames = 4;
  const TrainBatch batch = trainer_testing::synth_clip(clip);
  TrainerOptions options = trainer_testing::small_trainer_options();
  options.restart_probability = 0;
  ASSERT_EQ(options.iterations, 2);
  Trainer trainer(trainer_testing::seeded_model(1), options);
  ASSERT_EQ(trainer.model()->options().ba.implementation, ba::Implementation::kTorch);
  ASSERT_EQ(trainer.model()->options().ba.steps, 2);
  const int64_t before = device::host_reads();
  const StepReport report = trainer.train_step(batch);
  EXPECT_EQ(device::host_reads() - before, 2 * 5 + 2 + 1 + 1);
  EXPECT_EQ(report.runs, 1);
  EXPECT_FALSE(report.skipped);
  EXPECT_TRUE(std::isfinite(report.loss) && report.loss > 0.0);
  EXPECT_TRUE(std::isfinite(report.flow_epe) && report.flow_epe > 0.0);
  EXPECT_TRUE(std::isfinite(report.rotation_error_deg));
}

}  // namespace
}  // namespace fslam::train
