// The SLAM driver's device→host reads (fslam/slam/host_sync.h), counted on the CPU as a GPU run would make them:
// none inside a network update, one per frame that does not become a keyframe, a bounded few per keyframe
// (docs/slam_gpu.md lists them).
#include "fslam/slam/host_sync.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <vector>

#include "fslam/net/hybrid_flow_net.h"
#include "fslam/slam/network_flow_source.h"
#include "fslam/slam/slam_benchmark.h"
#include "fslam/slam/slam_options.h"
#include "synthetic_sequence.h"

namespace fslam::slam {
namespace {

TEST(HostSyncs, ANetworkUpdateReadsNothingAndTheMotionFilterReadsOnce) {
  const std::vector<data::Frame> frames = testing::small_loop_frames(3);
  at::manual_seed(0);
  at::set_num_threads(1);
  net::HybridFlowNet network{net::HybridFlowNetOptions{}};
  NetworkFlowSource source(network, false);
  const at::Tensor grid_intrinsics = frames[0].intrinsics.to(at::kFloat) / 8.0;
  std::vector<FrameEncoding> encodings;
  for (const data::Frame& frame : frames) {
    encodings.push_back(source.encode(frame, grid_intrinsics));
    source.encode_keyframe(frame, encodings.back());
  }
  int64_t before = host_syncs();
  source.motion(encodings[0], encodings[1], grid_intrinsics);
  EXPECT_EQ(host_syncs() - before, 1) << "the motion filter's flow is its one read";

  GraphUpdate update;
  update.poses = at::zeros({1, 3, 7});
  update.poses.select(-1, 6).fill_(1.0);
  update.poses[0][2][0] = 0.05;
  update.disps = at::ones({1, 3, 8, 8});
  update.intrinsics = grid_intrinsics.view({1, 1, 4}).expand({1, 3, 4}).contiguous();
  update.ii = at::tensor({0, 1, 1, 2}, at::kLong);
  update.jj = at::tensor({1, 0, 2, 1}, at::kLong);
  for (const FrameEncoding& e : encodings) update.encodings.push_back(&e);
  std::vector<EdgeFlowState> states(4);
  for (EdgeFlowState& s : states) update.edge_states.push_back(&s);
  update.ba = inference_ba_options(0.1, 1e-4, 0.2);
  update.ba.fixed_poses = 1;
  before = host_syncs();
  source.update(update);  // new edges
  source.update(update);  // edges with their states
  EXPECT_EQ(host_syncs() - before, 0) << "the driver's part of an update reads nothing back";
  EXPECT_TRUE(states[0].hidden.defined() && states[0].target.defined());
}

// The bounds of docs/slam_gpu.md, through the whole driver (the benchmark's run: random network, a keyframe every
// second frame, so that the initialisation and the frontend run during tracking).
TEST(HostSyncs, TheDriverReadsOncePerNonKeyframeAndAFewTimesPerKeyframe) {
  at::set_num_threads(1);
  SlamBenchOptions options;
  options.height = 64;
  options.width = 64;
  options.prior = false;
  options.frames = 22;
  options.warmup_frames = 0;
  options.keyframe_interval = 2;
  const SlamBenchResult r = run_slam_benchmark(options);
  ASSERT_EQ(r.keyframes_made, 11);
  const SyncProfile& syncs = r.host_syncs;
  EXPECT_EQ(syncs.non_keyframe.frames, 11);
  EXPECT_EQ(syncs.non_keyframe.max, 1);
  EXPECT_EQ(syncs.non_keyframe.total, 11);
  EXPECT_EQ(syncs.keyframe_before_init.frames, 7);
  EXPECT_LE(syncs.keyframe_before_init.max, 1);
  EXPECT_EQ(syncs.keyframe_init.frames, 1);
  EXPECT_LE(syncs.keyframe_init.max, 4);
  EXPECT_EQ(syncs.keyframe_frontend.frames, 3);
  EXPECT_LE(syncs.keyframe_frontend.max, 5);
  EXPECT_GE(syncs.keyframe_frontend.max, 3);
  // finish(): 3 per global pass (2 passes), 2 per filler batch (one batch per keyframe gap), 5 for the results.
  EXPECT_LE(syncs.finish, 3 * 2 + 2 * r.keyframes + 5);
  EXPECT_EQ(r.stats_host_syncs, syncs.total()) << "RunStats counts the same reads";
}

}  // namespace
}  // namespace fslam::slam
