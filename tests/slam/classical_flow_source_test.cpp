// The classical flow source (DIS optical flow, classical_flow_source.h): its grid flow against the renderer's exact
// flow on a two-frame pair (accuracy on textured visible pixels, zero confidence where the renderer says the point
// is hidden or out of view), the per-pair cache, a short SLAM run, and bad input.
#include "fslam/slam/classical_flow_source.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "fslam/data/readers.h"
#include "fslam/slam/pair_flow_cache.h"
#include "fslam/util/option_table.h"
#include "oracle_run.h"
#include "synthetic_sequence.h"
#include "test_support.h"

namespace fslam::slam {
namespace {

using testing::LoopPathOptions;

// A rendered pair: frames 0 and `second` of a 24-frame loop of radius 0.3 m (frame 3: 23 cm apart, so near boxes
// occlude the room behind them and parts of frame 0 leave the view).
struct RenderedPair {
  data::SynthOptions scene_options;
  data::Frame frame_i, frame_j;
  Eigen::Matrix3d k;
};

RenderedPair rendered_pair(int64_t height, int64_t width, int64_t second, uint64_t seed) {
  LoopPathOptions path;
  path.loop_frames = 24;
  path.height = height;
  path.width = width;
  RenderedPair pair;
  pair.scene_options = testing::scene_options(path);
  pair.scene_options.seed = seed;
  const data::SynthScene scene(pair.scene_options, 0);
  const auto poses = testing::loop_path(scene, path);
  pair.frame_i = testing::render_frame(scene, pair.scene_options, poses[0], 0);
  pair.frame_j = testing::render_frame(scene, pair.scene_options, poses.at(second), second);
  const auto& in = pair.scene_options.intrinsics;
  pair.k << in[0], 0, in[2], 0, in[1], in[3], 0, 0, 1;
  return pair;
}

Eigen::Isometry3d isometry_of(const at::Tensor& cam_from_world) {
  const at::Tensor p = cam_from_world.to(at::kDouble).contiguous();
  const double* v = p.data_ptr<double>();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(v[6], v[3], v[4], v[5]).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return t;
}

// What the renderer says about working pixel (x, y) of frame i in frame j.
struct ExactCorrespondence {
  Eigen::Vector2d in_j;  // working px
  bool visible = false;  // in view of j and not hidden there by something nearer
};

// The exact correspondence from the rendered depths and poses: the point at depth Z_i(x) moved into camera j, hidden
// when frame j's rendered depth at its projection is nearer by more than 2 % (the surfaces of the scene are boxes
// at least 10 cm apart, far more than 2 % of a few metres, and the rendered depth is exact where nothing occludes).
ExactCorrespondence exact(const RenderedPair& p, int64_t x, int64_t y) {
  const double z = p.frame_i.depth->index({y, x}).item<double>();
  const Eigen::Vector3d in_i = z * (p.k.inverse() * Eigen::Vector3d(x, y, 1));
  const Eigen::Vector3d in_j =
      isometry_of(*p.frame_j.cam_from_world) * (isometry_of(*p.frame_i.cam_from_world).inverse() * in_i);
  ExactCorrespondence out;
  const Eigen::Vector3d projected = p.k * in_j;
  out.in_j = projected.head<2>() / projected.z();
  const int64_t height = p.frame_i.height(), width = p.frame_i.width();
  const int64_t xj = std::lround(out.in_j.x()), yj = std::lround(out.in_j.y());
  if (in_j.z() <= 0 || xj < 0 || yj < 0 || xj >= width || yj >= height) return out;
  out.visible = in_j.z() < 1.02 * p.frame_j.depth->index({yj, xj}).item<double>();
  return out;
}

// One update on a graph of `encodings` (identity poses, unit depth: no guess from the map) with the single edge
// i → j; returns the edge's state (its target and confidence).
EdgeFlowState one_edge(ClassicalFlowSource& source, const std::vector<const FrameEncoding*>& encodings, int64_t i,
                       int64_t j, const RenderedPair& p) {
  const int64_t n = static_cast<int64_t>(encodings.size());
  const int64_t h = p.frame_i.height() / 8, w = p.frame_i.width() / 8;
  GraphUpdate update;
  update.poses = at::zeros({1, n, 7});
  update.poses.select(-1, 6).fill_(1);
  update.disps = at::ones({1, n, h, w});
  const auto& in = p.scene_options.intrinsics;
  update.intrinsics = at::tensor({in[0], in[1], in[2], in[3]}, at::kFloat).div(8).view({1, 1, 4}).expand({1, n, 4});
  update.ii = at::tensor({i}, at::kLong);
  update.jj = at::tensor({j}, at::kLong);
  update.encodings = encodings;
  EdgeFlowState state;
  update.edge_states = {&state};
  update.ba.fixed_poses = n;
  source.update(update);
  return state;
}

struct FlowScore {
  int64_t visible_cells = 0, confident_visible = 0, hidden_cells = 0, confident_hidden = 0;
  double mean_epe = 0, max_epe = 0;
};

// A grid flow of frame_i → frame_j against the renderer's: per grid pixel u (working pixel 8u) the exact grid target
// and how much of its 9×9 window is visible in frame j. EPE over the confident, fully visible grid pixels.
FlowScore score(const RenderedPair& p, const EdgeFlowState& state) {
  const auto target = state.target.accessor<float, 3>();
  const auto weight = state.weight.accessor<float, 3>();
  const int64_t h = state.target.size(0), w = state.target.size(1);
  const int64_t height = p.frame_i.height(), width = p.frame_i.width();
  FlowScore out;
  double sum_epe = 0;
  for (int64_t gy = 0; gy < h; ++gy) {
    for (int64_t gx = 0; gx < w; ++gx) {
      int64_t pixels = 0, visible = 0;
      for (int64_t y = std::max<int64_t>(8 * gy - 4, 0); y <= std::min<int64_t>(8 * gy + 4, height - 1); ++y) {
        for (int64_t x = std::max<int64_t>(8 * gx - 4, 0); x <= std::min<int64_t>(8 * gx + 4, width - 1); ++x) {
          ++pixels;
          visible += exact(p, x, y).visible;
        }
      }
      const bool confident = weight[gy][gx][0] > 0;
      if (visible == 0) {
        ++out.hidden_cells;
        out.confident_hidden += confident;
      }
      if (visible < pixels) continue;
      ++out.visible_cells;
      if (!confident) continue;
      ++out.confident_visible;
      const Eigen::Vector2d truth = exact(p, 8 * gx, 8 * gy).in_j / 8;
      const double epe = (Eigen::Vector2d(target[gy][gx][0], target[gy][gx][1]) - truth).norm();
      sum_epe += epe;
      out.max_epe = std::max(out.max_epe, epe);
    }
  }
  out.mean_epe = sum_epe / std::max<int64_t>(out.confident_visible, 1);
  return out;
}

TEST(ClassicalFlow, RecoversTheRenderedFlowAndGivesHiddenPixelsNoConfidence) {
  at::set_num_threads(1);
  const RenderedPair p = rendered_pair(96, 128, 3, 3);
  ClassicalFlowSource source;
  const FrameEncoding e_i = source.encode(p.frame_i, at::Tensor());
  const FrameEncoding e_j = source.encode(p.frame_j, at::Tensor());
  const FlowScore s = score(p, one_edge(source, {&e_i, &e_j}, 0, 1, p));
  std::printf(
      "classical flow pair: %ld fully visible cells, %ld confident; mean EPE %.4f grid px (max %.4f); %ld "
      "hidden cells, %ld confident\n",
      static_cast<long>(s.visible_cells), static_cast<long>(s.confident_visible), s.mean_epe, s.max_epe,
      static_cast<long>(s.hidden_cells), static_cast<long>(s.confident_hidden));
  ASSERT_GT(s.visible_cells, 0);
  EXPECT_GE(s.confident_visible, s.visible_cells / 2);
  EXPECT_LT(s.mean_epe, 0.1);
  EXPECT_LT(s.max_epe, 1.0);
  ASSERT_GT(s.hidden_cells, 0);
  EXPECT_EQ(s.confident_hidden, 0);
}

TEST(ClassicalFlow, AWidePairStartsFromTheComposedFlowsOfTheFramesBetween) {
  at::set_num_threads(1);
  const RenderedPair wide = rendered_pair(96, 128, 6, 3);
  const data::Frame middle = rendered_pair(96, 128, 3, 3).frame_j;
  // Directly: DIS from zero flow across the whole baseline.
  ClassicalFlowSource direct;
  const FrameEncoding d_a = direct.encode(wide.frame_i, at::Tensor());
  const FrameEncoding d_c = direct.encode(wide.frame_j, at::Tensor());
  const FlowScore from_zero = score(wide, one_edge(direct, {&d_a, &d_c}, 0, 1, wide));
  // Through the middle frame: the pairs (0, 3) and (3, 6) are cached (the motion filter's), so the wide edge starts
  // from their composition.
  ClassicalFlowSource chained;
  const FrameEncoding a = chained.encode(wide.frame_i, at::Tensor());
  const FrameEncoding b = chained.encode(middle, at::Tensor());
  const FrameEncoding c = chained.encode(wide.frame_j, at::Tensor());
  chained.motion(a, b, at::Tensor());
  chained.motion(b, c, at::Tensor());
  const FlowScore from_chain = score(wide, one_edge(chained, {&a, &b, &c}, 0, 2, wide));
  std::printf(
      "wide pair: from zero %ld of %ld confident, mean EPE %.4f grid px; from the chain %ld confident, mean "
      "EPE %.4f\n",
      static_cast<long>(from_zero.confident_visible), static_cast<long>(from_zero.visible_cells), from_zero.mean_epe,
      static_cast<long>(from_chain.confident_visible), from_chain.mean_epe);
  EXPECT_EQ(chained.stats().pairs_computed, 3);
  EXPECT_GE(from_chain.confident_visible, from_chain.visible_cells / 2);
  EXPECT_LT(from_chain.mean_epe, 0.1);
  // Why: from zero, DIS settles on a consistent but wrong flow that passes every check (measured: 9 of 130 grid
  // pixels confident, mean EPE 4.7 grid px).
  EXPECT_LT(from_chain.mean_epe, from_zero.mean_epe);
}

// With two intra-op threads the pair's two DIS runs and checks run one per thread (classical_pair_flow.h): the
// grid flows are the single thread's, bit for bit.
TEST(ClassicalFlow, APairsFlowDoesNotDependOnTheThreadCount) {
  const RenderedPair p = rendered_pair(96, 128, 3, 5);
  ClassicalFlowSource reference_source;
  const at::Tensor grey_i = reference_source.encode(p.frame_i, at::Tensor())[0];
  const at::Tensor grey_j = reference_source.encode(p.frame_j, at::Tensor())[0];
  const at::Tensor texture_i = grid_texture(grey_i), texture_j = grid_texture(grey_j);
  PairFlow flows[2];
  for (int threads = 1; threads <= 2; ++threads) {
    at::set_num_threads(threads);
    DisFlow forward(DisPreset::kMedium), backward(DisPreset::kMedium);
    flows[threads - 1] = classical_pair_flow(forward, backward, grey_i, grey_j, texture_i, texture_j, {});
  }
  at::set_num_threads(1);
  ASSERT_GT(flows[0].forward.weight.sum().item<double>(), 0);
  EXPECT_TRUE(flows[1].forward.target.equal(flows[0].forward.target));
  EXPECT_TRUE(flows[1].forward.weight.equal(flows[0].forward.weight));
  EXPECT_TRUE(flows[1].backward.target.equal(flows[0].backward.target));
  EXPECT_TRUE(flows[1].backward.weight.equal(flows[0].backward.weight));
}

// OpenCV's DIS, once given an initial flow, starts every later call from its output's contents; DisFlow keeps the
// calls without a guess apart, so a flow depends on its images and guess only.
TEST(ClassicalFlow, DisFlowDoesNotDependOnEarlierCalls) {
  at::set_num_threads(1);
  const RenderedPair p = rendered_pair(96, 128, 3, 5);
  ClassicalFlowSource encoder;
  const at::Tensor grey_i = encoder.encode(p.frame_i, at::Tensor())[0];
  const at::Tensor grey_j = encoder.encode(p.frame_j, at::Tensor())[0];
  DisFlow fresh(DisPreset::kMedium);
  const at::Tensor from_zero = fresh(grey_i, grey_j);
  const at::Tensor guess = at::full({96, 128, 2}, 3.0f);
  const at::Tensor from_guess = fresh(grey_i, grey_j, guess);
  DisFlow used(DisPreset::kMedium);
  used(grey_j, grey_i, guess);
  EXPECT_TRUE(used(grey_i, grey_j).equal(from_zero));
  EXPECT_TRUE(used(grey_i, grey_j, guess).equal(from_guess));
  EXPECT_TRUE(fresh(grey_i, grey_j).equal(from_zero));
}

TEST(ClassicalFlow, EachPairIsComputedOnceAndServesBothDirections) {
  at::set_num_threads(1);
  const auto frames = testing::small_loop_frames(3);
  ClassicalFlowSource source;
  std::vector<FrameEncoding> encodings;
  for (const data::Frame& f : frames) encodings.push_back(source.encode(f, at::Tensor()));
  const auto graph = [&](std::vector<EdgeFlowState>& states) {
    GraphUpdate update;
    update.poses = at::zeros({1, 3, 7});
    update.poses.select(-1, 6).fill_(1);
    update.disps = at::ones({1, 3, 8, 8});
    update.intrinsics = at::tensor({6.4f, 6.4f, 3.9375f, 3.9375f}).view({1, 1, 4}).expand({1, 3, 4}).contiguous();
    update.ii = at::tensor({0, 1, 0, 2, 1, 2}, at::kLong);
    update.jj = at::tensor({1, 0, 2, 0, 2, 1}, at::kLong);
    for (const FrameEncoding& e : encodings) update.encodings.push_back(&e);
    for (EdgeFlowState& s : states) update.edge_states.push_back(&s);
    update.ba.fixed_poses = 1;
    return update;
  };
  // The motion filter's pair (0, 1) first: computed, both directions kept.
  source.motion(encodings[0], encodings[1], at::Tensor());
  EXPECT_EQ(source.stats().pairs_computed, 1);
  std::vector<EdgeFlowState> states(6);
  GraphUpdate update = graph(states);
  for (int iteration = 0; iteration < 3; ++iteration) source.update(update);
  // Three unordered pairs, each computed once; the first iteration found (0, 1), (1, 0) and the reverses of the two
  // new pairs in the cache; later iterations reused every edge's stored target.
  EXPECT_EQ(source.stats().pairs_computed, 3);
  EXPECT_EQ(source.stats().cache_hits, 4);
  EXPECT_EQ(source.stats().edge_reuses, 12);
  // A new graph over the same frames (the backend's): all six from the cache.
  std::vector<EdgeFlowState> fresh(6);
  GraphUpdate again = graph(fresh);
  source.update(again);
  EXPECT_EQ(source.stats().pairs_computed, 3);
  EXPECT_EQ(source.stats().cache_hits, 10);
  for (size_t k = 0; k < 6; ++k) EXPECT_TRUE(fresh[k].target.equal(states[k].target)) << k;
  // With room for one pair only, a pair pushed out is computed again (and counted).
  ClassicalFlowOptions small;
  small.cache_pairs = 1;
  ClassicalFlowSource forgetful(small);
  forgetful.motion(encodings[0], encodings[1], at::Tensor());
  forgetful.motion(encodings[0], encodings[1], at::Tensor());
  EXPECT_EQ(forgetful.stats().pairs_computed, 1);
  forgetful.motion(encodings[0], encodings[2], at::Tensor());
  forgetful.motion(encodings[0], encodings[1], at::Tensor());
  EXPECT_EQ(forgetful.stats().pairs_computed, 3);
}

// The filled flow (the motion filter's and the guess chains' starting flow) is computed once per kept pair, from
// that pair's flow, and goes with it.
TEST(PairFlowCache, KeepsAPairsFilledFlowUntilThePairIsReplacedOrDropped) {
  const auto grid_flow = [](double shift) {
    const at::Tensor u = at::arange(5, at::kFloat).view({1, 5}).expand({4, 5});
    const at::Tensor v = at::arange(4, at::kFloat).view({4, 1}).expand({4, 5});
    GridFlow flow;
    flow.target = at::stack({u + shift, v - shift}, -1).contiguous();
    flow.weight = at::ones({4, 5, 2});
    flow.weight.select(1, 0).zero_();  // an untrusted column: filled from its neighbours
    return flow;
  };
  PairFlowCache cache(2);
  EXPECT_EQ(cache.find_filled(0, 1), nullptr);
  const GridFlow flow = grid_flow(1.5);
  cache.insert(0, 1, flow);
  const at::Tensor* filled = cache.find_filled(0, 1);
  ASSERT_NE(filled, nullptr);
  EXPECT_TRUE(filled->equal(filled_grid_flow(flow)));
  EXPECT_TRUE(at::allclose(filled->select(1, 0).select(-1, 0), at::full({4}, 1.5), 1e-6, 1e-6)) << *filled;
  EXPECT_TRUE(cache.find_filled(0, 1)->is_same(*filled)) << "computed again";
  const GridFlow other = grid_flow(-2.0);
  cache.insert(0, 1, other);
  EXPECT_TRUE(cache.find_filled(0, 1)->equal(filled_grid_flow(other)));
  cache.insert(1, 2, flow);
  cache.insert(2, 3, flow);
  EXPECT_EQ(cache.find_filled(0, 1), nullptr);
  EXPECT_EQ(cache.find(0, 1), nullptr);
}

// converged_decrease: an update reports convergence once its BA lowers the cost by less than that fraction; the
// first update from unit depths lowers it by far more, and with the option at 0 no update reports it.
TEST(ClassicalFlow, AnUpdateReportsConvergenceOnceItsBaNoLongerLowersTheCost) {
  at::set_num_threads(1);
  const auto frames = testing::small_loop_frames(3);
  for (const double tolerance : {0.0, 0.01}) {
    ClassicalFlowOptions options;
    options.converged_decrease = tolerance;
    ClassicalFlowSource source(options);
    std::vector<FrameEncoding> encodings;
    for (const data::Frame& f : frames) encodings.push_back(source.encode(f, at::Tensor()));
    std::vector<EdgeFlowState> states(4);
    GraphUpdate update;
    update.poses = at::zeros({1, 3, 7});
    update.poses.select(-1, 6).fill_(1);
    update.disps = at::ones({1, 3, 8, 8});
    update.intrinsics = at::tensor({6.4f, 6.4f, 3.9375f, 3.9375f}).view({1, 1, 4}).expand({1, 3, 4}).contiguous();
    update.ii = at::tensor({0, 1, 1, 2}, at::kLong);
    update.jj = at::tensor({1, 0, 2, 1}, at::kLong);
    for (const FrameEncoding& e : encodings) update.encodings.push_back(&e);
    for (EdgeFlowState& s : states) update.edge_states.push_back(&s);
    update.ba.fixed_poses = 1;
    update.ba.implementation = ba::Implementation::kFused;
    int first_converged = -1;
    for (int iteration = 0; iteration < 30 && first_converged < 0; ++iteration) {
      source.update(update);
      if (update.converged) first_converged = iteration;
    }
    if (tolerance == 0) {
      EXPECT_EQ(first_converged, -1);
    } else {
      EXPECT_GT(first_converged, 0) << "the first update starts from unit depths";
      EXPECT_GE(first_converged, 0) << "30 updates on fixed targets did not converge";
    }
  }
}

TEST(ClassicalFlow, ShortSlamRunIsAccurateWithEveryFramePosed) {
  at::set_num_threads(1);
  LoopPathOptions path;
  path.loop_frames = 48;
  path.height = 96;
  path.width = 128;
  data::SynthOptions s = testing::scene_options(path);
  s.seed = 3;
  const data::SynthScene scene(s, 0);
  const auto truth = testing::loop_path(scene, path);
  auto source = std::make_shared<ClassicalFlowSource>();
  SlamSystem system(testing::small_grid_options(), source, path.height, path.width);
  for (size_t f = 0; f < truth.size(); ++f)
    ASSERT_TRUE(system.track(testing::render_frame(scene, s, truth[f], static_cast<int64_t>(f))));
  const SlamResult result =
      system.finish([&](int64_t index) { return testing::render_frame(scene, s, truth.at(index), index); });
  ASSERT_TRUE(result.complete) << result.stats.message;
  ASSERT_EQ(result.frames.size(), truth.size());
  for (const FramePose& p : result.frames) ASSERT_TRUE(at::isfinite(p.cam_from_world).all().item<bool>());
  const testing::AteSummary ate = testing::sim3_ate(result.frames, truth);
  std::printf(
      "classical SLAM: %ld keyframes, ATE %.5f m of a %.3f m path (%.3f %%); %ld pairs computed, %ld cache "
      "hits, %ld edge reuses\n",
      static_cast<long>(result.stats.keyframes), ate.rmse, ate.path_length, 100 * ate.rmse / ate.path_length,
      static_cast<long>(source->stats().pairs_computed), static_cast<long>(source->stats().cache_hits),
      static_cast<long>(source->stats().edge_reuses));
  EXPECT_GE(result.stats.keyframes, 6);
  EXPECT_LT(ate.rmse, 0.02 * ate.path_length);
}

// Real images: EuRoC V1_01's first 95 frames, the drone still on the ground (../shared/data). DIS on the real
// camera's noise and texture must not make a still camera drift, nor keyframes of it.
TEST(ClassicalFlow, AStillCameraOnRealImagesDoesNotDrift) {
  const std::filesystem::path root = fslam::testing::shared_data_dir() / "sequences" / "euroc_V1_01_micro";
  if (!std::filesystem::exists(root)) GTEST_SKIP() << "no shared EuRoC micro sequence at " << root;
  at::set_num_threads(1);
  data::ReaderOptions reader;
  reader.height = 240;
  reader.width = 320;
  auto sequence = data::open_euroc(root, reader);
  SlamOptions options = testing::small_grid_options();
  options.motion_thresh = 1.5;  // configs/slam/classical.yaml's, at this 30×40 grid
  SlamSystem system(options, std::make_shared<ClassicalFlowSource>(), 240, 320);
  for (int64_t f = 0; f < sequence->size(); ++f) ASSERT_TRUE(system.track(sequence->read(f)));
  const SlamResult r = system.finish([&](int64_t index) { return sequence->read(index); });
  ASSERT_EQ(static_cast<int64_t>(r.frames.size()), sequence->size());
  EXPECT_LE(r.stats.keyframes, 2);
  const Eigen::Vector3d first = testing::centre_of(r.frames.front().cam_from_world);
  double drift = 0, turn = 0;
  for (const FramePose& p : r.frames) {
    ASSERT_TRUE(at::isfinite(p.cam_from_world).all().item<bool>());
    drift = std::max(drift, (testing::centre_of(p.cam_from_world) - first).norm());
    // cam_from_world [tx, ty, tz, qx, qy, qz, qw]: the angle from the first frame's rotation, 2·acos|⟨q₀, q⟩|.
    const double dot =
        (p.cam_from_world.narrow(0, 3, 4) * r.frames.front().cam_from_world.narrow(0, 3, 4)).sum().item<double>();
    turn = std::max(turn, 2 * std::acos(std::min(1.0, std::abs(dot))));
  }
  std::printf("classical SLAM on a still real camera: %ld keyframes, drift %.5f (scene depth 1), turn %.3f deg\n",
              static_cast<long>(r.stats.keyframes), drift, turn * 180 / M_PI);
  // Unit scale: the first keyframe's inverse depth is 1, so 0.01 is 1 % of the scene depth.
  EXPECT_LT(drift, 0.01);
  EXPECT_LT(turn * 180 / M_PI, 0.5);
}

TEST(ClassicalFlow, BadInputIsNamedAndATexturelessImageHasNoConfidence) {
  ClassicalFlowSource source;
  data::Frame frame = testing::small_loop_frames(1)[0];
  const FrameEncoding good = source.encode(frame, at::Tensor());

  data::Frame one_channel = frame;
  one_channel.index = 7;
  one_channel.image = frame.image.slice(0, 0, 1).contiguous();
  EXPECT_NE(fslam::testing::error_of([&] {
              source.encode(one_channel, at::Tensor());
            }).find("frame 7's image must be [3, H, W] uint8 RGB, got [1, 64, 64]"),
            std::string::npos);

  data::Frame larger = frame;
  larger.index = 3;
  larger.image = at::zeros({3, 64, 80}, at::kByte);
  const FrameEncoding other_size = source.encode(larger, at::Tensor());
  EXPECT_NE(fslam::testing::error_of([&] {
              source.motion(good, other_size, at::Tensor());
            }).find("frame 0 is 64x64 but frame 3 is 64x80"),
            std::string::npos);

  // A uniform grey frame: DIS finds a consistent zero flow, but there is no texture to measure it on.
  data::Frame grey = frame;
  grey.index = 1;
  grey.image = at::full({3, 64, 64}, 128, at::kByte);
  const FrameEncoding flat = source.encode(grey, at::Tensor());
  grey.index = 2;
  const FrameEncoding flat_too = source.encode(grey, at::Tensor());
  EXPECT_EQ(source.motion(flat, good, at::Tensor()), 0.0);
  EXPECT_EQ(source.motion(flat, flat_too, at::Tensor()), 0.0);

  ClassicalFlowOptions bad;
  bad.consistency_thresh = -1;
  EXPECT_NE(fslam::testing::error_of([&] {
              ClassicalFlowSource{bad};
            }).find("classical.consistency_thresh must be >= 0.0, got -1.0"),
            std::string::npos);
}

}  // namespace
}  // namespace fslam::slam
