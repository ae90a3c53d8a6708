// The SLAM driver's device→host reads and those of the core it calls (fslam/slam/host_sync.h, one counter with
// device/host_read.h), counted on the CPU as a GPU run would make them: a network update reads only what the core
// reads, a frame that does not become a keyframe reads twice (the motion filter), a keyframe what its updates read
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

// The motion filter: its flow (the driver's read) and its update operator's source frames (the core's). A network
// update: the update operator's source frames (1) and the fused BA call of 2 steps (2 + 4 per step:
// tests/train/host_reads_test.cpp), nothing of the driver's own.
TEST(HostSyncs, ANetworkUpdateReadsWhatTheCoreReadsAndTheMotionFilterReadsTwice) {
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
  EXPECT_EQ(host_syncs() - before, 1 + 1) << "the motion filter's flow and its update operator's source frames";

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
  ASSERT_EQ(update.ba.implementation, ba::Implementation::kFused);
  ASSERT_EQ(update.ba.steps, 2);
  before = host_syncs();
  source.update(update);  // new edges
  source.update(update);  // edges with their states
  EXPECT_EQ(host_syncs() - before, 2 * (1 + 2 + 4 * 2)) << "the driver's part of an update reads nothing back";
  EXPECT_TRUE(states[0].hidden.defined() && states[0].target.defined());
}

// The counts of docs/slam_gpu.md, through the whole driver (the benchmark's run: random network, a keyframe every
// second frame, so that the initialisation and the frontend run during tracking). Every network update of the driver
// reads 11 times (1 + a fused BA of 2 steps: 2 + 4 * 2), so a frame's count follows from the updates it runs.
TEST(HostSyncs, EachTrackedFrameReadsItsDriverReadsAndElevenPerNetworkUpdate) {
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
  const SlamOptions defaults;
  ASSERT_EQ(defaults.frontend.init_iterations, 8);
  ASSERT_EQ(defaults.frontend.iterations, 3);
  ASSERT_EQ(defaults.frontend.extra_iterations, 2);
  ASSERT_EQ(defaults.backend.passes, (std::vector<int64_t>{7, 12}));
  ASSERT_EQ(defaults.filler.iterations, 6);
  constexpr int64_t kUpdate = 1 + 2 + 4 * 2;
  constexpr int64_t kMotion = 1 + 1;  // its flow and its update operator's source frames
  const SyncProfile& syncs = r.host_syncs;
  EXPECT_EQ(syncs.non_keyframe.frames, 11);
  EXPECT_EQ(syncs.non_keyframe.max, kMotion);
  EXPECT_EQ(syncs.non_keyframe.total, 11 * kMotion);
  EXPECT_EQ(syncs.keyframe_before_init.frames, 7);
  EXPECT_EQ(syncs.keyframe_before_init.total, 6 * kMotion) << "the first frame reads nothing";
  EXPECT_EQ(syncs.keyframe_init.frames, 1);
  // Motion, the proximity search, two update_graph calls of 8 updates and a finiteness read each.
  EXPECT_EQ(syncs.keyframe_init.max, kMotion + 1 + 2 * (8 * kUpdate + 1));
  EXPECT_EQ(syncs.keyframe_frontend.frames, 3);
  // Motion, the proximity search, update_graph (3 updates, finiteness), the redundancy distance, then either the
  // removal (the final filler, which the benchmark runs, queues the removed keyframe without a read; the online one
  // re-anchors with 1) or the second update_graph (2 updates, finiteness).
  const int64_t frontend_before_the_choice = kMotion + 1 + (3 * kUpdate + 1) + 1;
  EXPECT_GE(syncs.keyframe_frontend.max, frontend_before_the_choice);
  EXPECT_LE(syncs.keyframe_frontend.max, frontend_before_the_choice + 2 * kUpdate + 1);
  // finish(): per global pass (7 and 12 updates) the proximity search, the scale, update_graph's updates and
  // finiteness; per filler batch (one per keyframe gap at most) its 2 reads and 6 updates; resolve and the map (5).
  EXPECT_LE(syncs.finish, (3 + 7 * kUpdate) + (3 + 12 * kUpdate) + (2 + 6 * kUpdate) * r.keyframes + 5);
  EXPECT_EQ(r.stats_host_syncs, syncs.total()) << "RunStats counts the same reads";
}

}  // namespace
}  // namespace fslam::slam
