// The BA the training unroll runs, from the training initial state (poses 2… at pose 1, inverse depth 1) with the
// exact flow targets of a rendered clip: the poses it reaches against the ground truth, which is its exact solution.
// These are the checks behind docs/training.md's "Does it learn": the BA itself converges; the depth damping η
// decides how fast.
#include <gtest/gtest.h>

#include "fslam/ba/bundle_adjustment.h"
#include "fslam/geom/projective.h"
#include "fslam/train/losses.h"
#include "synth_clip.h"

namespace fslam::train {
namespace {

struct Convergence {
  double initial_deg = 0, final_deg = 0;
};

// `steps` BA steps with target = the ground truth's projection of each grid pixel, weight ω everywhere, η constant.
Convergence converge(const TrainBatch& batch, double omega, double eta, bool use_geometry, int64_t steps) {
  const net::GraphState initial = initial_graph_state(batch);
  const at::Tensor true_grid_disps = restart_disparity(batch.disps);  // rows and columns 3::8, as the grid
  const geom::EdgeProjection truth =
      geom::project_edges(batch.poses, true_grid_disps, initial.intrinsics, batch.ii, batch.jj, false);
  ba::BaProblem problem;
  problem.poses = initial.poses;
  problem.disps = initial.disps;
  problem.intrinsics = initial.intrinsics;
  problem.ii = batch.ii;
  problem.jj = batch.jj;
  problem.target = truth.coords;
  problem.weight = at::full_like(truth.coords, omega);
  problem.eta = at::full_like(initial.disps, eta);
  ba::BaOptions options;
  options.steps = steps;
  options.use_geometry = use_geometry;
  const ba::BaResult solved = ba::bundle_adjust(problem, options);
  return {geodesic_pose_loss(batch.poses, initial.poses, batch.ii, batch.jj).rotation_error_deg,
          geodesic_pose_loss(batch.poses, solved.poses, batch.ii, batch.jj).rotation_error_deg};
}

TrainBatch clip_at_96x128() {
  trainer_testing::SynthClipOptions clip;
  clip.frames = 4;
  return trainer_testing::synth_clip(clip);
}

TEST(TrainingBa, ExactTargetsWithoutDampingReachTheTruthInAFewGaussNewtonSteps) {
  const TrainBatch batch = clip_at_96x128();
  const Convergence flow_only = converge(batch, 0.5, 0.0, /*use_geometry=*/false, 6);
  EXPECT_GT(flow_only.initial_deg, 1.0);  // measured 5.08°
  EXPECT_LT(flow_only.final_deg, 0.01);   // measured 0.0015°
  // With the geometry residual nearly off (its weight is 1 − mean ω) the same.
  EXPECT_LT(converge(batch, 0.99, 0.0, /*use_geometry=*/true, 8).final_deg, 0.01);  // measured 0.0001°
}

TEST(TrainingBa, TheUntrainedDepthDampingHoldsTheDepthsAtThisResolution) {
  // η of the untrained head: 0.01·softplus(0). At 96×128 the depth block's data term per pixel is about 1/16 of
  // what it is at DROID-SLAM's 384×512 (it falls with the grid focal length squared), so η dominates it there and
  // 8 BA steps (4 training iterations) end 700 times further from the truth than without η; η/16 (DROID's balance
  // of η and data term) gets nearly three times closer.
  const TrainBatch batch = clip_at_96x128();
  const double untrained_eta = 0.01 * std::log(2.0);
  const Convergence droid_scale = converge(batch, 0.5, untrained_eta, /*use_geometry=*/false, 8);
  const Convergence rescaled = converge(batch, 0.5, untrained_eta / 16, /*use_geometry=*/false, 8);
  EXPECT_GT(droid_scale.final_deg, 0.5);                       // measured 1.02° (from 5.08°)
  EXPECT_LT(rescaled.final_deg, 0.6 * droid_scale.final_deg);  // measured 0.38°
}

}  // namespace
}  // namespace fslam::train
