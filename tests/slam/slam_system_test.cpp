// The SLAM driver end to end: the oracle flow source on rendered sequences with exact ground truth (accuracy,
// every frame posed, keyframe counts), the buffer-full stop, a static real camera, and the network flow source.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "fslam/data/readers.h"
#include "fslam/net/hybrid_flow_net.h"
#include "fslam/net/stage_profiler.h"
#include "fslam/slam/keyframe_buffer.h"
#include "fslam/slam/network_flow_source.h"
#include "fslam/slam/proximity_edges.h"
#include "oracle_run.h"
#include "test_support.h"

namespace fslam::slam {
namespace {

using testing::AteSummary;
using testing::LoopPathOptions;

bool all_finite(const SlamResult& result) {
  for (const FramePose& p : result.frames) {
    if (!at::isfinite(p.cam_from_world).all().item<bool>()) return false;
  }
  for (const SlamKeyframe& k : result.keyframes) {
    if (!at::isfinite(k.disp).all().item<bool>() || !at::isfinite(k.cam_from_world).all().item<bool>()) return false;
  }
  return true;
}

// The 64-frame oracle run (a 48-frame circle closing on itself, then 16 frames of pure rotation), made once for the
// tests that read it.
const testing::OracleRun& loop_with_rotation() {
  static const testing::OracleRun run = [] {
    LoopPathOptions path;
    path.loop_frames = 48;
    path.rotation_frames = 16;
    return testing::run_oracle(path, testing::small_grid_options());
  }();
  return run;
}

TEST(SlamOracle, LoopWithPureRotationIsAccurateAndEveryFramePosed) {
  const testing::OracleRun& run = loop_with_rotation();
  const SlamResult& r = run.result;
  ASSERT_TRUE(r.complete) << r.stats.message;
  ASSERT_EQ(r.frames.size(), run.truth.size());
  for (size_t f = 0; f < r.frames.size(); ++f) EXPECT_EQ(r.frames[f].frame_index, static_cast<int64_t>(f));
  EXPECT_TRUE(all_finite(r));
  EXPECT_GE(r.stats.keyframes, 8);
  EXPECT_LE(r.stats.keyframes, static_cast<int64_t>(run.truth.size()) / 2);
  const AteSummary ate = testing::sim3_ate(r.frames, run.truth);
  std::vector<FramePose> keyframes;
  for (const FramePose& p : r.frames) {
    if (p.keyframe) keyframes.push_back(p);
  }
  const AteSummary keyframe_ate = testing::sim3_ate(keyframes, run.truth);
  std::printf("oracle loop: ATE %.2e m (keyframes %.2e m) over %.3f m, %lld keyframes, %.2f s\n", ate.rmse,
              keyframe_ate.rmse, ate.path_length, static_cast<long long>(r.stats.keyframes), r.stats.seconds);
  // The bound for exact flow: 0.01 % of the path (measured: below 1e-6 of it).
  EXPECT_LT(ate.rmse, 1e-4 * ate.path_length)
      << "ATE " << ate.rmse << " m over a " << ate.path_length << " m path, " << r.stats.keyframes << " keyframes";
}

// The filler with edges from the keyframe before each frame alone (filler.from_next_keyframe false): one exact flow
// per frame still poses it exactly.
TEST(SlamOracle, TheFillerPosesEveryFrameFromTheKeyframeBeforeAlone) {
  LoopPathOptions path;
  path.loop_frames = 48;
  SlamOptions options = testing::small_grid_options();
  options.filler.from_next_keyframe = false;
  const testing::OracleRun run = testing::run_oracle(path, options);
  const SlamResult& r = run.result;
  ASSERT_TRUE(r.complete) << r.stats.message;
  ASSERT_EQ(r.frames.size(), run.truth.size());
  EXPECT_TRUE(all_finite(r));
  const AteSummary ate = testing::sim3_ate(r.frames, run.truth);
  EXPECT_LT(ate.rmse, 1e-4 * ate.path_length) << "ATE " << ate.rmse << " m over " << ate.path_length << " m";
}

// The oracle with a limited reach (FlowSource::reach), as the classical source has.
class ReachLimitedOracle final : public FlowSource {
 public:
  explicit ReachLimitedOracle(double reach) : reach_(reach) {}
  FrameEncoding encode(const data::Frame& frame, const at::Tensor& k) override { return oracle_.encode(frame, k); }
  void encode_keyframe(const data::Frame& frame, FrameEncoding& e) override { oracle_.encode_keyframe(frame, e); }
  double motion(const FrameEncoding& a, const FrameEncoding& b, const at::Tensor& k) override {
    return oracle_.motion(a, b, k);
  }
  void update(GraphUpdate& update) override { oracle_.update(update); }
  std::string name() const override { return "oracle with a reach"; }
  double reach() const override { return reach_; }

 private:
  OracleFlowSource oracle_;
  double reach_;
};

TEST(SlamOracle, AKeyframeWhoseRemovalWouldPassTheSourcesReachStays) {
  const testing::OracleRun& unlimited = loop_with_rotation();
  ASSERT_GT(unlimited.result.stats.removed_keyframes, 0);
  // With a reach of 1e-3 grid px a keyframe goes only where its neighbours coincide (the path passes a pose twice),
  // and no proximity edge is added: the band edges alone still make an exact map.
  LoopPathOptions path;
  path.loop_frames = 48;
  path.rotation_frames = 16;
  const testing::OracleRun run =
      testing::run_oracle(path, testing::small_grid_options(), 3, std::make_shared<ReachLimitedOracle>(1e-3));
  const SlamResult& r = run.result;
  ASSERT_TRUE(r.complete) << r.stats.message;
  std::printf("reach 1e-3: %lld keyframes (%lld removed); unlimited: %lld (%lld removed)\n",
              static_cast<long long>(r.stats.keyframes), static_cast<long long>(r.stats.removed_keyframes),
              static_cast<long long>(unlimited.result.stats.keyframes),
              static_cast<long long>(unlimited.result.stats.removed_keyframes));
  EXPECT_LT(r.stats.removed_keyframes, unlimited.result.stats.removed_keyframes);
  EXPECT_GT(r.stats.keyframes, unlimited.result.stats.keyframes);
  ASSERT_EQ(r.frames.size(), run.truth.size());
  const AteSummary ate = testing::sim3_ate(r.frames, run.truth);
  EXPECT_LT(ate.rmse, 1e-4 * ate.path_length);
}

// Camera-0 → camera-f rotation of a world→camera pose [7] (independent of the world's gauge and scale).
Eigen::Matrix3d rotation_of(const at::Tensor& pose) {
  const at::Tensor p = pose.to(at::kDouble).contiguous();
  const double* v = p.data_ptr<double>();
  return Eigen::Quaterniond(v[6], v[3], v[4], v[5]).normalized().toRotationMatrix();
}
Eigen::Matrix3d rotation_of(const base::Rigid3d& cam_from_world) {
  return cam_from_world.rotation.normalized().toRotationMatrix();
}

// A short circle to build the map, then a fast yaw swing in place (up to 12° per frame, ±46°): no baseline, so only
// the rotation is observable; every frame's orientation relative to frame 0 must come out right.
TEST(SlamOracle, FastPureRotationKeepsEveryFramesOrientation) {
  LoopPathOptions path;
  path.loop_frames = 32;
  path.rotation_frames = 24;
  path.rotation_amplitude = 0.8;
  const testing::OracleRun run = testing::run_oracle(path, testing::small_grid_options());
  const SlamResult& r = run.result;
  ASSERT_TRUE(r.complete) << r.stats.message;
  ASSERT_EQ(r.frames.size(), run.truth.size());
  EXPECT_TRUE(all_finite(r));
  const Eigen::Matrix3d est0 = rotation_of(r.frames[0].cam_from_world), ref0 = rotation_of(run.truth[0]);
  double worst_rotating = 0, worst_circle = 0;  // degrees
  for (const FramePose& p : r.frames) {
    const Eigen::Matrix3d est = rotation_of(p.cam_from_world) * est0.transpose();
    const Eigen::Matrix3d ref = rotation_of(run.truth.at(p.frame_index)) * ref0.transpose();
    double& worst = p.frame_index >= path.loop_frames ? worst_rotating : worst_circle;
    worst = std::max(worst, Eigen::AngleAxisd(est.transpose() * ref).angle() * 180 / M_PI);
  }
  const AteSummary ate = testing::sim3_ate(r.frames, run.truth);
  std::printf(
      "fast rotation: worst orientation error %.4f deg rotating, %.4f deg on the circle; ATE %.2e m over "
      "%.3f m, %lld keyframes\n",
      worst_rotating, worst_circle, ate.rmse, ate.path_length, static_cast<long long>(r.stats.keyframes));
  EXPECT_LT(worst_rotating, 0.02);
  EXPECT_LT(worst_circle, 0.02);
  EXPECT_LT(ate.rmse, 1e-4 * ate.path_length);
}

// The circle's end comes back to its start: on the final map, the backend's rule (proximity edges over all keyframes,
// backend thresholds) joins keyframes further apart than the frontend's window can reach, i.e. it closes the loop.
TEST(SlamOracle, TheBackendConnectsTheLoopsEndToItsStart) {
  const SlamOptions options = testing::small_grid_options();  // loop_with_rotation()'s
  const testing::OracleRun& run = loop_with_rotation();
  const SlamResult& r = run.result;
  ASSERT_TRUE(r.complete) << r.stats.message;
  const int64_t n = static_cast<int64_t>(r.keyframes.size());
  ASSERT_GT(n, options.frontend.window);
  const auto& first = r.keyframes.front();
  KeyframeBuffer map(n, first.disp.size(0), first.disp.size(1));
  for (const SlamKeyframe& k : r.keyframes) {
    map.append({k.frame_index, k.timestamp, k.cam_from_world.to(at::kFloat), k.disp, k.intrinsics, k.colour, {}});
  }
  const auto edges = proximity_edges(map, FactorGraph(), 0, 0, options.backend.proximity, options.beta,
                                     options.backend.edges_per_keyframe * n);
  int64_t widest = 0;
  for (const auto& [i, j] : edges) widest = std::max(widest, std::abs(i - j));
  std::printf("backend graph on the final map: %zu edges over %lld keyframes, widest span %lld slots\n", edges.size(),
              static_cast<long long>(n), static_cast<long long>(widest));
  EXPECT_GT(widest, options.frontend.window);
  const AteSummary ate = testing::sim3_ate(r.frames, run.truth);
  EXPECT_LT(ate.rmse, 1e-4 * ate.path_length);
}

TEST(SlamOracle, FullBufferStopsWithAMessageAndKeepsEverythingSoFar) {
  LoopPathOptions path;
  path.loop_frames = 48;
  SlamOptions options = testing::small_grid_options();
  options.warmup = 3;
  options.buffer = 5;
  const testing::OracleRun run = testing::run_oracle(path, options);
  const SlamResult& r = run.result;
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.stats.message.find("keyframe buffer full"), std::string::npos) << r.stats.message;
  EXPECT_LT(run.frames_fed, static_cast<int64_t>(run.truth.size()));
  EXPECT_EQ(static_cast<int64_t>(r.frames.size()), run.frames_fed);
  EXPECT_EQ(r.stats.keyframes, 5);
  EXPECT_TRUE(all_finite(r));
}

TEST(SlamStatic, EurocMicroSequenceDoesNotDriftAndMakesFewKeyframes) {
  const std::filesystem::path root = fslam::testing::shared_data_dir() / "sequences" / "euroc_V1_01_micro";
  if (!std::filesystem::exists(root)) GTEST_SKIP() << "no shared EuRoC micro sequence at " << root;
  data::ReaderOptions reader;
  reader.height = 240;
  reader.width = 320;
  auto sequence = data::open_euroc(root, reader);
  OracleFlowOptions oracle;
  oracle.fallback_depth = 3.0;  // EuRoC has no depth: a room-sized constant (exact flow for a still camera)
  SlamOptions options = testing::small_grid_options();
  options.motion_thresh = 2.4;  // DROID-SLAM's, at the DROID-sized 30×40 grid
  SlamSystem system(options, std::make_shared<OracleFlowSource>(oracle), 240, 320);
  for (int64_t f = 0; f < sequence->size(); ++f) ASSERT_TRUE(system.track(sequence->read(f)));
  const SlamResult r = system.finish();
  ASSERT_EQ(static_cast<int64_t>(r.frames.size()), sequence->size());
  EXPECT_TRUE(all_finite(r));
  EXPECT_LE(r.stats.keyframes, 3);
  const Eigen::Vector3d first = testing::centre_of(r.frames.front().cam_from_world);
  double drift = 0;
  for (const FramePose& p : r.frames) drift = std::max(drift, (testing::centre_of(p.cam_from_world) - first).norm());
  // Unit scale: the first keyframe's inverse depth is 1, so 0.01 is 1 % of the scene depth.
  EXPECT_LT(drift, 0.01);
}

TEST(SlamNetwork, UntrainedNetworkRunsOnBlackBlurredAndRepeatedFrames) {
  std::vector<data::Frame> frames = testing::small_loop_frames(8);
  frames[2].image = at::zeros_like(frames[2].image);  // black
  frames[4].image =
      at::avg_pool2d(frames[4].image.to(at::kFloat).unsqueeze(0), 9, 1, 4).squeeze(0).to(at::kByte);  // blurred
  frames[6].image = frames[5].image.clone();                                                          // repeated
  at::manual_seed(0);
  at::set_num_threads(1);  // small problems: thread barriers cost more than they save on a loaded machine
  net::HybridFlowNet network{net::HybridFlowNetOptions{}};
  SlamOptions options = testing::small_grid_options();
  options.warmup = 3;
  options.motion_thresh = 1e-6;  // every frame a keyframe: exercise the frontend on every one
  options.backend.passes = {1};
  SlamSystem system(options, std::make_shared<NetworkFlowSource>(network, true), 64, 64);
  for (size_t f = 0; f < frames.size(); ++f) {
    frames[f].index = static_cast<int64_t>(f);
    ASSERT_TRUE(system.track(frames[f]));
  }
  const SlamResult r = system.finish();
  EXPECT_EQ(r.frames.size(), frames.size());
  EXPECT_TRUE(all_finite(r));
  EXPECT_GE(r.stats.keyframes, 2);
  EXPECT_EQ(r.stats.flow_source, "network");
}

// DROID-SLAM's motion filter (motion_filter.py) runs the correlation and the update operator and nothing else: no
// BA, no reliability masks (seen through the stages the profiler observes); its value is the mean ‖ΔF‖ of the
// prediction step() would start from.
TEST(SlamNetwork, MotionFilterRunsCorrelationAndUpdateOnly) {
  const std::vector<data::Frame> frames = testing::small_loop_frames(8);
  at::manual_seed(0);
  net::HybridFlowNet network{net::HybridFlowNetOptions{}};
  NetworkFlowSource source(network, false);
  const data::Frame& a = frames[0];
  const data::Frame& b = frames[3];
  const at::Tensor grid_intrinsics = a.intrinsics.to(at::kFloat) / 8.0;
  FrameEncoding ea = source.encode(a, grid_intrinsics);
  source.encode_keyframe(a, ea);
  const FrameEncoding eb = source.encode(b, grid_intrinsics);
  double flow = 0;
  std::map<std::string, double> stages;
  {
    const net::StageProfiler profiler{c10::Device(c10::kCPU)};
    flow = source.motion(ea, eb, grid_intrinsics);
    stages = profiler.stage_ms();
  }
  EXPECT_TRUE(stages.count("update operator") && stages.count("correlation lookup"));
  EXPECT_FALSE(stages.count("BA")) << "the motion filter ran a BA";
  EXPECT_FALSE(stages.count("reliability masks")) << "the motion filter computed masks";
  EXPECT_GT(flow, 0.0);
  EXPECT_TRUE(std::isfinite(flow));
}

// The context (GRU hidden state and input) is computed for keyframes only, the descriptor once per frame: with a
// motion threshold no frame reaches, only the first frame becomes a keyframe; with one every frame reaches, all do
// (the network's encoder stages counted by the profiler).
TEST(SlamNetwork, ContextRunsForKeyframesOnlyAndTheDescriptorOncePerFrame) {
  const std::vector<data::Frame> frames = testing::small_loop_frames(8);
  at::set_num_threads(1);
  for (const double threshold : {1e9, 1e-9}) {
    at::manual_seed(0);
    net::HybridFlowNet network{net::HybridFlowNetOptions{}};
    SlamOptions options = testing::small_grid_options();
    options.warmup = 3;
    options.motion_thresh = threshold;
    options.backend.passes = {};
    SlamSystem system(options, std::make_shared<NetworkFlowSource>(network, false), 64, 64);
    std::map<std::string, int64_t> calls;
    {
      const net::StageProfiler profiler{c10::Device(c10::kCPU)};
      for (size_t f = 0; f < frames.size(); ++f) ASSERT_TRUE(system.track(frames[f]));
      calls = profiler.stage_calls();
    }
    // Every frame made a keyframe (some are removed again by the frontend), or only the first.
    const int64_t keyframes_made = threshold > 1 ? 1 : static_cast<int64_t>(frames.size());
    EXPECT_EQ(calls["adaptation encode"], static_cast<int64_t>(frames.size())) << "threshold " << threshold;
    EXPECT_EQ(calls["context encode"], keyframes_made) << "threshold " << threshold;
    system.finish();
  }
}

}  // namespace
}  // namespace fslam::slam
