// The SLAM driver's parts against independent references: the frame distance against the analytic flow of a
// translated plane, the factor graph's renumbering, proximity edges' band and budget, keyframe removal keeping
// absolute poses, and the shipped configs.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "fslam/geom/se3.h"
#include "fslam/slam/factor_graph.h"
#include "fslam/slam/frame_distance.h"
#include "fslam/slam/graph_update.h"
#include "fslam/slam/keyframe_buffer.h"
#include "fslam/slam/next_keyframe.h"
#include "fslam/slam/peak_memory.h"
#include "fslam/slam/proximity_edges.h"
#include "fslam/slam/slam_config.h"
#include "fslam/slam/trajectory_filler.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

at::Tensor pose(double tx, double ty, double tz, double yaw = 0) {
  return at::tensor({tx, ty, tz, 0.0, std::sin(yaw / 2), 0.0, std::cos(yaw / 2)}, at::kFloat);
}

TEST(FrameDistance, TranslatedFrontoParallelPlaneGivesItsAnalyticFlow) {
  // A plane at depth Z = 2 and a camera moved by tx: every pixel flows by fx·tx/Z, rotation or not.
  const int64_t h = 12, w = 16;
  const double fx = 10, tx = 0.4, z = 2.0;
  const at::Tensor poses = at::stack({pose(0, 0, 0), pose(-tx, 0, 0)});
  const at::Tensor disps = at::full({2, h, w}, 1.0 / z, at::kFloat);
  const at::Tensor intrinsics = at::tensor({fx, fx, 7.5, 5.5}, at::kFloat).repeat({2, 1});
  const at::Tensor d =
      frame_distance(poses, disps, intrinsics, at::tensor({0}, at::kLong), at::tensor({1}, at::kLong), 0.3, true);
  // Every pixel flows by the same amount, also those whose flow leaves the image (they count, as in DROID-SLAM).
  EXPECT_NEAR(d.item<double>(), fx * tx / z, 1e-4);
  const at::Tensor same =
      frame_distance(poses, disps, intrinsics, at::tensor({0}, at::kLong), at::tensor({0}, at::kLong), 0.3, true);
  EXPECT_NEAR(same.item<double>(), 0.0, 1e-6);
}

// DROID-SLAM's frame_distance_kernel (src/droid_kernels.cu), written out per pixel in double: T_ij = T_j·T_i⁻¹; at
// pixel (u, v) with inverse depth d, X = ((u − cx)/fx, (v − cy)/fy, 1, d); the full flow of R·X_xyz + t·d with
// weight β and the translation-only flow of X_xyz + t·d with weight 1 − β, each counted where its Z > 0.25; the
// weighted mean, or 1000 below 75 % of the total weight.
struct Rigid {
  double r[3][3];
  double t[3];
};

Rigid rigid_of(const at::Tensor& pose) {  // [7] = (t, q_xyzw)
  const at::Tensor p = pose.to(at::kDouble);
  const double x = p[3].item<double>(), y = p[4].item<double>(), z = p[5].item<double>(), w = p[6].item<double>();
  Rigid g{{{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
           {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
           {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}},
          {p[0].item<double>(), p[1].item<double>(), p[2].item<double>()}};
  return g;
}

double droid_frame_distance(const Rigid& gi, const Rigid& gj, const at::Tensor& disp, double fx, double fy, double cx,
                            double cy, double beta) {
  Rigid ij{};  // R = Rj·Riᵀ, t = tj − R·ti
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      ij.r[a][b] = 0;
      for (int c = 0; c < 3; ++c) ij.r[a][b] += gj.r[a][c] * gi.r[b][c];
    }
  }
  for (int a = 0; a < 3; ++a) {
    ij.t[a] = gj.t[a];
    for (int b = 0; b < 3; ++b) ij.t[a] -= ij.r[a][b] * gi.t[b];
  }
  const at::Tensor d = disp.to(at::kDouble);
  double accum = 0, valid = 0, total = 0;
  for (int64_t v = 0; v < d.size(0); ++v) {
    for (int64_t u = 0; u < d.size(1); ++u) {
      const double p[3] = {(u - cx) / fx, (v - cy) / fy, 1.0};
      const double di = d[v][u].item<double>();
      double full[3], translated[3];
      for (int a = 0; a < 3; ++a) {
        full[a] = ij.r[a][0] * p[0] + ij.r[a][1] * p[1] + ij.r[a][2] * p[2] + ij.t[a] * di;
        translated[a] = p[a] + ij.t[a] * di;
      }
      for (const auto& [x, weight] : {std::pair<const double*, double>{full, beta}, {translated, 1 - beta}}) {
        total += weight;
        if (x[2] > 0.25) {
          accum += weight * std::hypot(fx * x[0] / x[2] + cx - u, fy * x[1] / x[2] + cy - v);
          valid += weight;
        }
      }
    }
  }
  return valid / (total + 1e-8) < 0.75 ? 1000.0 : accum / valid;
}

TEST(FrameDistance, IsDroidSlamsKernelPerPixel) {
  const int64_t h = 12, w = 16;
  const double fx = 11, fy = 10, cx = 7.5, cy = 5.5, beta = 0.3;
  at::manual_seed(3);
  // Frame 1 rotated by 0.3 rad (yaw) and moved: much of its flow leaves the image and still counts; frame 2 moved
  // 3 units forward through the scene at depth ≤ 2.5, so most points end behind it.
  const at::Tensor poses = at::stack({pose(0.1, 0, 0.05), pose(-0.2, 0.05, -0.1, 0.3), pose(0, 0, -3.0)});
  const at::Tensor disps = 0.4 + 0.6 * at::rand({3, h, w});
  const at::Tensor intrinsics = at::tensor({fx, fy, cx, cy}, at::kFloat).repeat({3, 1});
  const at::Tensor ii = at::tensor({0, 1, 0, 2}, at::kLong), jj = at::tensor({1, 0, 2, 0}, at::kLong);
  const at::Tensor one_way = frame_distance(poses, disps, intrinsics, ii, jj, beta, false);
  const at::Tensor both = frame_distance(poses, disps, intrinsics, ii, jj, beta, true);
  std::vector<double> expected;
  for (int64_t k = 0; k < 4; ++k) {
    const int64_t i = ii[k].item<int64_t>(), j = jj[k].item<int64_t>();
    expected.push_back(droid_frame_distance(rigid_of(poses[i]), rigid_of(poses[j]), disps[i], fx, fy, cx, cy, beta));
    EXPECT_NEAR(one_way[k].item<double>(), expected.back(), 1e-4 * expected.back()) << "edge " << i << " -> " << j;
  }
  EXPECT_LT(expected[0], 1000.0);
  EXPECT_EQ(expected[2], 1000.0) << "the scene should end behind frame 2";
  EXPECT_NEAR(both[0].item<double>(), 0.5 * (expected[0] + expected[1]), 1e-4 * expected[0]);
  EXPECT_NEAR(both[1].item<double>(), both[0].item<double>(), 1e-9);
  // β weighs the full motion: at β = 0 only the translation-only flow counts, which a pure rotation does not have.
  const at::Tensor rotation_only = at::stack({pose(0, 0, 0), pose(0, 0, 0, 0.05)});
  const at::Tensor zero = at::tensor({0}, at::kLong), one = at::tensor({1}, at::kLong);
  EXPECT_NEAR(frame_distance(rotation_only, disps.narrow(0, 0, 2), intrinsics.narrow(0, 0, 2), zero, one, 0.0, false)
                  .item<double>(),
              0.0, 1e-9);
  EXPECT_GT(frame_distance(rotation_only, disps.narrow(0, 0, 2), intrinsics.narrow(0, 0, 2), zero, one, 1.0, false)
                .item<double>(),
            0.4);
}

// The plain LibTorch composite frame_distance was until 2026-12-25 (float64 tensors [E, h, w] through se3::act): the
// host loop must give its values on a map like a SLAM run's. The poses are float64 here: float32 quaternions are unit
// to ~1e-7 only, and then composing them as quaternions (the composite) or as matrices (the loop) differs at ~1e-6 px.
at::Tensor composite_frame_distance(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                    const at::Tensor& ii, const at::Tensor& jj, double beta) {
  const at::Tensor relative = geom::se3::mul(poses.index_select(0, jj), geom::se3::inv(poses.index_select(0, ii)));
  const at::Tensor d = disps.index_select(0, ii).to(at::kDouble);
  const at::Tensor k = intrinsics.index_select(0, ii).to(at::kDouble);
  const int64_t h = d.size(1), w = d.size(2);
  const at::Tensor v = at::arange(h, d.options()).view({1, h, 1}).expand_as(d);
  const at::Tensor u = at::arange(w, d.options()).view({1, 1, w}).expand_as(d);
  auto column = [&](int64_t c) { return k.select(-1, c).view({-1, 1, 1}); };
  const at::Tensor x = (u - column(2)) / column(0), y = (v - column(3)) / column(1);
  const at::Tensor homogeneous = at::stack({x, y, at::ones_like(x), d}, -1);
  const at::Tensor pose = relative.to(at::kDouble).view({-1, 1, 1, 7});
  const at::Tensor full = geom::se3::act(pose, homogeneous).narrow(-1, 0, 3);
  const at::Tensor translated = homogeneous.narrow(-1, 0, 3) + d.unsqueeze(-1) * pose.narrow(-1, 0, 3);
  auto magnitude = [&](const at::Tensor& p) {
    const at::Tensor z = p.select(-1, 2), in_front = z > 0.25, safe_z = at::where(in_front, z, at::ones_like(z));
    const at::Tensor du = column(0) * p.select(-1, 0) / safe_z + column(2) - u;
    const at::Tensor dv = column(1) * p.select(-1, 1) / safe_z + column(3) - v;
    return std::pair{at::sqrt(du * du + dv * dv), in_front.to(at::kDouble)};
  };
  const auto [full_flow, full_valid] = magnitude(full);
  const auto [translation_flow, translation_valid] = magnitude(translated);
  const at::Tensor accum =
      (beta * full_valid * full_flow + (1 - beta) * translation_valid * translation_flow).flatten(1).sum(1);
  const at::Tensor valid = (beta * full_valid + (1 - beta) * translation_valid).flatten(1).sum(1);
  return at::where(valid / (h * w + 1e-8) < 0.75, at::full_like(valid, 1000.0), accum / valid.clamp_min(1e-12));
}

TEST(FrameDistance, MatchesThePlainLibTorchComposite) {
  const int64_t n = 10, h = 30, w = 40;
  at::manual_seed(11);
  std::vector<at::Tensor> keyframes;
  auto unit_pose = [](double tx, double ty, double tz, double yaw) {
    return at::tensor({tx, ty, tz, 0.0, std::sin(yaw / 2), 0.0, std::cos(yaw / 2)}, at::kDouble);
  };
  for (int64_t k = 0; k < n; ++k) keyframes.push_back(unit_pose(0.07 * k, 0.01 * k, -0.05 * k, 0.04 * k));
  keyframes.push_back(unit_pose(0, 0, -4.0, 0));  // the scene ends behind it: its pairs are "far"
  const at::Tensor poses = at::stack(keyframes);
  const at::Tensor disps = 0.2 + 0.5 * at::rand({n + 1, h, w});
  const at::Tensor intrinsics = at::tensor({40.0, 41.0, 19.5, 14.5}, at::kFloat).repeat({n + 1, 1});
  std::vector<int64_t> is, js;
  for (int64_t i = 0; i <= n; ++i) {
    for (int64_t j = 0; j <= n; ++j) is.push_back(i), js.push_back(j);
  }
  const at::Tensor ii = at::tensor(is, at::kLong), jj = at::tensor(js, at::kLong);
  for (const double beta : {0.0, 0.3, 1.0}) {
    const at::Tensor forward = composite_frame_distance(poses, disps, intrinsics, ii, jj, beta);
    const at::Tensor backward = composite_frame_distance(poses, disps, intrinsics, jj, ii, beta);
    EXPECT_TRUE(at::allclose(frame_distance(poses, disps, intrinsics, ii, jj, beta, false), forward, 1e-9, 1e-9))
        << "beta " << beta;
    EXPECT_TRUE(at::allclose(frame_distance(poses, disps, intrinsics, ii, jj, beta, true), 0.5 * (forward + backward),
                             1e-9, 1e-9))
        << "beta " << beta;
    EXPECT_EQ(forward[n].item<double>(), 1000.0) << "keyframe 0 seen from behind keyframe 10 should be far";
    EXPECT_LT(forward[1].item<double>(), 1000.0);
  }
}

TEST(FrameDistance, RefusesAPairOutsideTheMap) {
  const at::Tensor poses = at::stack({pose(0, 0, 0), pose(0.1, 0, 0)});
  const at::Tensor disps = at::ones({2, 4, 5}), intrinsics = at::tensor({4.0, 4.0, 2.0, 1.5}).repeat({2, 1});
  try {
    frame_distance(poses, disps, intrinsics, at::tensor({0}, at::kLong), at::tensor({2}, at::kLong), 0.3, true);
    FAIL() << "a pair outside the map should be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("pair 0 (0, 2) is outside the 2 frames"), std::string::npos) << e.what();
  }
}

TEST(FactorGraph, RemovingASlotDropsItsEdgesAndRenumbersLaterOnes) {
  FactorGraph graph;
  EXPECT_TRUE(graph.add(0, 1));
  EXPECT_FALSE(graph.add(0, 1));
  EXPECT_FALSE(graph.add(2, 2));
  graph.add(1, 2);
  graph.add(3, 2);
  graph.add(3, 0);
  graph.remove_slot(2);
  ASSERT_EQ(graph.size(), 2);
  EXPECT_TRUE(graph.contains(0, 1));
  EXPECT_TRUE(graph.contains(2, 0));
  graph.age_all();
  graph.add(1, 2);
  graph.keep_youngest(1);
  ASSERT_EQ(graph.size(), 1);
  EXPECT_TRUE(graph.contains(1, 2));
}

KeyframeBuffer line_of_keyframes(int64_t n, double spacing) {
  KeyframeBuffer buffer(n + 2, 6, 8);
  for (int64_t k = 0; k < n; ++k) {
    KeyframeData kf;
    kf.frame_index = 10 * k;
    kf.timestamp = static_cast<double>(k);
    kf.pose = pose(-spacing * k, 0, 0);
    kf.disp = at::full({6, 8}, 0.5, at::kFloat);
    kf.intrinsics = at::tensor({6.0, 6.0, 3.5, 2.5}, at::kFloat);
    kf.colour = at::zeros({3, 6, 8}, at::kByte);
    buffer.append(std::move(kf));
  }
  return buffer;
}

TEST(ProximityEdges, BandEdgesBothWaysThenNearbyPairsWithinTheBudget) {
  const KeyframeBuffer buffer = line_of_keyframes(8, 0.1);  // 0.3 grid px between neighbours
  FactorGraph graph;
  ProximityOptions options{1, 0, 5.0};
  const auto edges = proximity_edges(buffer, graph, 0, 0, options, 0.3, -1);
  FactorGraph chosen;
  for (const auto& [i, j] : edges) EXPECT_TRUE(chosen.add(i, j)) << i << "," << j;
  for (int64_t i = 1; i < 8; ++i) {
    for (int64_t j = std::max<int64_t>(0, i - 2); j < i; ++j) {
      EXPECT_TRUE(chosen.contains(i, j) && chosen.contains(j, i)) << i << "," << j;
    }
  }
  EXPECT_TRUE(chosen.contains(7, 0));  // 2.1 grid px < 5: a proximity edge
  // DROID-SLAM's budget (add_proximity_factors: `if len(es) > max_factors: break` before each pair): the 13 band
  // pairs' 26 edges always come, and count.
  const auto limited = proximity_edges(buffer, graph, 0, 0, options, 0.3, 10);
  EXPECT_EQ(limited.size(), 26u);
  // With every band edge already in the graph they still count: at 28, pairs are taken at counts 26 and 28 (each
  // ≤ 28), and none at 30.
  FactorGraph banded;
  for (int64_t i = 1; i < 8; ++i) {
    for (int64_t j = std::max<int64_t>(0, i - 2); j < i; ++j) {
      banded.add(i, j);
      banded.add(j, i);
    }
  }
  EXPECT_EQ(proximity_edges(buffer, banded, 0, 0, options, 0.3, 28).size(), 4u);
  EXPECT_EQ(proximity_edges(buffer, banded, 0, 0, options, 0.3, 25).size(), 0u);
}

TEST(ProximityEdges, NoCandidateBeyondTheFlowSourcesReach) {
  // Translation only along x at one depth: every pixel moves 0.3 grid px per neighbour, so a pair's full motion is
  // 0.3 |i − j| (both ways), whatever β.
  const KeyframeBuffer buffer = line_of_keyframes(8, 0.1);
  const ProximityOptions options{1, 0, 5.0};
  const auto near = proximity_edges(buffer, FactorGraph(), 0, 0, options, 0.3, -1, 1.0);
  FactorGraph chosen;
  for (const auto& [i, j] : near) chosen.add(i, j);
  for (int64_t i = 0; i < 8; ++i) {
    for (int64_t j = 0; j < 8; ++j) {
      if (i == j) continue;
      // Band edges (|i − j| ≤ 2) always; proximity pairs while 0.3 |i − j| ≤ 1.0, i.e. 3 apart; none further.
      EXPECT_EQ(chosen.contains(i, j), std::abs(i - j) <= 3) << i << "," << j;
    }
  }
  EXPECT_EQ(proximity_edges(buffer, FactorGraph(), 0, 0, options, 0.3, -1, 0.5).size(), 26u);  // band edges only
}

// An edge state as a flow source leaves it: target and confidence [h, w, 2] marked with the edge's value.
EdgeFlowState state_marked(double value) {
  EdgeFlowState s;
  s.target = at::full({6, 8, 2}, value, at::kFloat);
  s.weight = at::full({6, 8, 2}, value / 100.0, at::kFloat);
  return s;
}

// DROID-SLAM's inactive edges (factor_graph.py rm_factors(store=True), __filter_repeated_edges, rm_keyframe) over a
// scripted sequence: which edges are active and inactive after each event, and the targets they keep.
TEST(FactorGraph, RemovedEdgesStayInactiveWithTheirTargetsAndAreNotAddedAgain) {
  FactorGraph graph;
  for (const auto& [i, j] : std::vector<std::pair<int64_t, int64_t>>{{0, 1}, {1, 0}, {1, 2}, {2, 1}, {2, 3}}) {
    graph.add(i, j);
  }
  for (GraphEdge& e : graph.edges()) {
    if (!(e.i == 2 && e.j == 3)) e.state = state_marked(10.0 * e.i + e.j);  // (2, 3): never updated
  }
  for (int k = 0; k < 3; ++k) graph.age_all();
  graph.add(3, 2);  // age 0
  // The frontend's max_age rule: every edge older than 2 goes, stored when it carries a target and confidence.
  graph.remove_if([](const GraphEdge& e) { return e.age > 2; }, /*store=*/true);
  ASSERT_EQ(graph.size(), 1);
  EXPECT_EQ(graph.edges()[0].i, 3);
  ASSERT_EQ(graph.inactive().size(), 4u) << "(2, 3) had no state and is dropped";
  for (const InactiveEdge& e : graph.inactive()) {
    EXPECT_EQ(e.target[0][0][0].item<float>(), static_cast<float>(10.0 * e.i + e.j)) << e.i << "," << e.j;
    EXPECT_FLOAT_EQ(e.weight[5][7][1].item<float>(), static_cast<float>((10.0 * e.i + e.j) / 100.0));
  }
  // An inactive pair is never re-added with a fresh state; the dropped one may come back.
  EXPECT_TRUE(graph.contains(1, 2));
  EXPECT_FALSE(graph.add(1, 2));
  EXPECT_TRUE(graph.add(2, 3));
  // Removing keyframe 1 drops the inactive edges touching it and renumbers the others (rm_keyframe).
  graph.remove_slot(1);
  ASSERT_EQ(graph.inactive().size(), 0u) << "every stored edge touched slot 1";
  ASSERT_EQ(graph.size(), 2);
  graph.edges()[1].state = state_marked(12.0);  // (2, 3) renumbered to (1, 2)
  graph.keep_youngest(1);                       // equal ages: the later one goes, stored
  ASSERT_EQ(graph.inactive().size(), 1u);
  EXPECT_EQ(graph.inactive()[0].i, 1);
  EXPECT_EQ(graph.inactive()[0].j, 2);
  EXPECT_EQ(graph.size(), 1);
}

// A flow source that records what an update hands it and changes nothing.
class RecordingSource : public FlowSource {
 public:
  FrameEncoding encode(const data::Frame&, const at::Tensor&) override { return {}; }
  void encode_keyframe(const data::Frame&, FrameEncoding&) override {}
  double motion(const FrameEncoding&, const FrameEncoding&, const at::Tensor&) override { return 0; }
  void update(GraphUpdate& update) override {
    ++calls;
    window = update.poses.size(1);
    fixed = update.ba.fixed_poses;
    edges = update.ii.numel();
    edges_from_first = update.ii.eq(0).sum().item<int64_t>();
    inactive_ii = update.inactive_ii;
    inactive_jj = update.inactive_jj;
    inactive_target = update.inactive_target;
    update.converged = calls >= converged_after;
  }
  std::string name() const override { return "recording"; }
  int converged_after = 1 << 30;  // calls after which the source reports convergence
  int calls = 0;
  int64_t window = 0, fixed = 0, edges = 0, edges_from_first = 0;
  at::Tensor inactive_ii, inactive_jj, inactive_target;
};

TEST(GraphUpdate, InactiveEdgesNearTheWindowJoinTheBaWithTheirStoredTargets) {
  KeyframeBuffer buffer = line_of_keyframes(8, 0.1);
  FactorGraph graph;
  // Inactive: (1, 2) and (2, 4) end before first_free − 3 = 3; (3, 4) and (4, 3) are inside.
  for (const auto& [i, j] : std::vector<std::pair<int64_t, int64_t>>{{1, 2}, {2, 4}, {3, 4}, {4, 3}}) {
    graph.add(i, j);
  }
  for (GraphEdge& e : graph.edges()) e.state = state_marked(10.0 * e.i + e.j);
  graph.remove_if([](const GraphEdge&) { return true; }, /*store=*/true);
  for (const auto& [i, j] : std::vector<std::pair<int64_t, int64_t>>{{5, 6}, {6, 5}, {6, 7}, {7, 6}}) {
    graph.add(i, j);
  }
  RecordingSource source;
  GraphUpdateOptions options;
  options.iterations = 2;
  options.use_inactive = true;
  update_graph(source, buffer, graph, options);
  EXPECT_EQ(source.calls, 2);
  // first_free = max(1, min i + 1) = 6; the window starts at slot 3, the oldest end of a used inactive edge.
  EXPECT_EQ(source.window, 5);
  EXPECT_EQ(source.fixed, 3);
  ASSERT_TRUE(source.inactive_ii.defined());
  EXPECT_TRUE(at::equal(source.inactive_ii, at::tensor({0, 1}, at::kLong)));
  EXPECT_TRUE(at::equal(source.inactive_jj, at::tensor({1, 0}, at::kLong)));
  EXPECT_EQ(source.inactive_target[0][0][2][3][0].item<float>(), 34.0f);
  EXPECT_EQ(source.inactive_target[0][1][2][3][1].item<float>(), 43.0f);
  // Without use_inactive (the backend's fresh graphs) none join.
  options.use_inactive = false;
  update_graph(source, buffer, graph, options);
  EXPECT_EQ(source.window, 3);
  EXPECT_FALSE(source.inactive_ii.defined());
}

// A source that reports convergence is not called again in that update_graph call, but every edge still ages by
// all of the call's iterations (the removal rules read the age); the next call starts afresh.
TEST(GraphUpdate, AConvergedSourceIsNotCalledAgainAndTheEdgesStillAge) {
  KeyframeBuffer buffer = line_of_keyframes(4, 0.1);
  FactorGraph graph;
  graph.add(1, 2);
  graph.add(2, 3);
  RecordingSource source;
  source.converged_after = 2;
  GraphUpdateOptions options;
  options.iterations = 5;
  update_graph(source, buffer, graph, options);
  EXPECT_EQ(source.calls, 2);
  for (const GraphEdge& e : graph.edges()) EXPECT_EQ(e.age, 5);
  update_graph(source, buffer, graph, options);
  EXPECT_EQ(source.calls, 3) << "a new call runs its first update whatever the last call reported";
  for (const GraphEdge& e : graph.edges()) EXPECT_EQ(e.age, 10);
  // Converged on the flow-only first iteration: the first geometry iteration runs (a different cost), then stops.
  options.geometry_after_first = true;
  update_graph(source, buffer, graph, options);
  EXPECT_EQ(source.calls, 5);
  for (const GraphEdge& e : graph.edges()) EXPECT_EQ(e.age, 15);
}

// depth_video.py normalize: the mean inverse depth becomes 1, the translations scale with it, and every flow the
// map induces (its frame distances) stays as it was.
TEST(KeyframeBuffer, NormalizingTheScaleKeepsEveryInducedFlow) {
  KeyframeBuffer buffer = line_of_keyframes(4, 0.1);
  for (int64_t k = 0; k < 4; ++k) buffer.disps()[k].fill_(0.1 * (k + 1));
  buffer.disps()[2][3][4] = 0.9;
  const at::Tensor ii = at::tensor({0, 1, 3}, at::kLong), jj = at::tensor({2, 3, 0}, at::kLong);
  const at::Tensor before = frame_distance(buffer.poses(), buffer.disps(), buffer.intrinsics(), ii, jj, 0.3, true);
  const double mean = buffer.disps().mean().item<double>();
  const at::Tensor translation = buffer.poses().narrow(1, 0, 3).clone();
  EXPECT_NEAR(buffer.normalize_scale(), mean, 1e-6);
  EXPECT_NEAR(buffer.disps().mean().item<double>(), 1.0, 1e-6);
  EXPECT_TRUE(at::allclose(buffer.poses().narrow(1, 0, 3), translation * mean, 1e-6, 1e-6));
  const at::Tensor after = frame_distance(buffer.poses(), buffer.disps(), buffer.intrinsics(), ii, jj, 0.3, true);
  EXPECT_TRUE(at::allclose(after, before, 1e-5, 1e-6)) << before << after;
}

// droid_frontend.py _init_next_state on keyframes moving 0.1 along x with inverse depths 0.1, 0.2, 0.3, 0.4: the
// median of slots [t1 − 3, t1 − 1) = {0.2, 0.3} is 0.25; with damping 0.5 the pose moves half a step further.
TEST(NextKeyframe, IsDroidSlamsNextStateOfMedianDepthAndDampedVelocity) {
  KeyframeBuffer buffer = line_of_keyframes(4, 0.1);
  for (int64_t k = 0; k < 4; ++k) buffer.disps()[k].fill_(0.1 * (k + 1));
  SlamOptions options;
  KeyframeGuess guess = next_keyframe_guess(buffer, options);
  EXPECT_NEAR(guess.disp[3][5].item<double>(), 0.25, 1e-6);
  EXPECT_TRUE(at::equal(guess.pose, buffer.poses()[3])) << "damping 0 keeps the newest pose";
  options.motion_damping = 0.5;
  guess = next_keyframe_guess(buffer, options);
  EXPECT_NEAR(guess.pose[0].item<double>(), -0.35, 1e-6);
  EXPECT_NEAR(guess.pose.narrow(0, 1, 5).abs().max().item<double>(), 0.0, 1e-6);
  EXPECT_NEAR(guess.pose[6].item<double>(), 1.0, 1e-6);
  options.depth_window = 3;
  options.depth_quantile = 0.0;
  EXPECT_NEAR(next_keyframe_guess(buffer, options).disp[0][0].item<double>(), 0.1, 1e-6);
}

// DROID-SLAM's filler poses every frame of the stream after the global BA, a removed keyframe too: in final mode
// it becomes a pending frame like the others (posed at the end against the keyframes around it).
TEST(TrajectoryFiller, FinalModeReposesARemovedKeyframeAtTheEnd) {
  KeyframeBuffer buffer = line_of_keyframes(3, 0.2);
  FillerOptions options;
  options.mode = FillerMode::kFinal;
  TrajectoryFiller filler(options);
  for (int64_t k = 0; k < 3; ++k) filler.add_keyframe(10 * k, k);
  filler.add_pending(15, 1.5, FrameEncoding{}, buffer.intrinsics()[1].clone());
  ASSERT_EQ(filler.pending(), 1);
  filler.on_keyframe_removed(buffer, 1);
  buffer.remove(1);
  EXPECT_EQ(filler.pending(), 2);
  const auto poses = filler.resolve(buffer);
  ASSERT_EQ(poses.size(), 4u);
  EXPECT_FALSE(poses[1].keyframe);
  EXPECT_EQ(poses[1].frame_index, 10);
  // Until it is posed it takes the pose of the keyframe before it, as every pending frame.
  EXPECT_TRUE(at::allclose(poses[1].cam_from_world, buffer.poses()[0].to(at::kDouble), 1e-6, 1e-6));
}

// The filler's updates of a batch stop once the source reports convergence, as update_graph's do.
TEST(TrajectoryFiller, AConvergedSourceEndsTheBatchsUpdates) {
  KeyframeBuffer buffer = line_of_keyframes(2, 0.2);
  FillerOptions options;
  options.mode = FillerMode::kFinal;
  options.iterations = 6;
  TrajectoryFiller filler(options);
  filler.add_keyframe(0, 0);
  filler.add_keyframe(10, 1);
  filler.add_pending(5, 0.5, FrameEncoding{at::zeros({1})}, buffer.intrinsics()[0].clone());
  RecordingSource source;
  source.converged_after = 2;
  filler.fill(source, buffer);
  EXPECT_EQ(source.calls, 2);
  EXPECT_EQ(filler.pending(), 0);
  // A source that never converges gets every update.
  filler.add_pending(6, 0.6, FrameEncoding{at::zeros({1})}, buffer.intrinsics()[0].clone());
  RecordingSource unconverged;
  filler.fill(unconverged, buffer);
  EXPECT_EQ(unconverged.calls, 6);
}

// DROID-SLAM's filler graph: the keyframes before and after a batch, both fixed, then its frames. Without the
// next keyframe's edges the graph holds the keyframe before alone.
TEST(TrajectoryFiller, TheNextKeyframeJoinsTheBatchsGraphOnlyWhenAsked) {
  KeyframeBuffer buffer = line_of_keyframes(2, 0.2);
  for (const bool from_next : {true, false}) {
    FillerOptions options;
    options.mode = FillerMode::kFinal;
    options.from_next_keyframe = from_next;
    TrajectoryFiller filler(options);
    filler.add_keyframe(0, 0);
    filler.add_keyframe(10, 1);
    filler.add_pending(4, 0.4, FrameEncoding{at::zeros({1})}, buffer.intrinsics()[0].clone());
    filler.add_pending(6, 0.6, FrameEncoding{at::zeros({1})}, buffer.intrinsics()[0].clone());
    RecordingSource source;
    filler.fill(source, buffer);
    const int64_t keyframes = from_next ? 2 : 1;
    EXPECT_EQ(source.window, keyframes + 2) << from_next;
    EXPECT_EQ(source.fixed, keyframes) << from_next;
    EXPECT_EQ(source.edges, keyframes * 2) << from_next;
    EXPECT_EQ(source.edges_from_first, 2) << from_next;
    // Either way each frame starts between the keyframes (interpolated by time): 0.4 and 0.6 of the way.
    const auto poses = filler.resolve(buffer);  // in the order added: the keyframes, then frames 4 and 6
    ASSERT_EQ(poses.size(), 4u);
    ASSERT_EQ(poses[2].frame_index, 4);
    EXPECT_NEAR(poses[2].cam_from_world[0].item<double>(), -0.08, 1e-6) << from_next;
    EXPECT_NEAR(poses[3].cam_from_world[0].item<double>(), -0.12, 1e-6) << from_next;
  }
}

// Online, a removed keyframe and its frames keep their poses of the moment, anchored at the keyframe before.
TEST(TrajectoryFiller, RemovedKeyframeKeepsItsAndItsFramesAbsolutePoses) {
  KeyframeBuffer buffer = line_of_keyframes(3, 0.2);
  FillerOptions online;
  online.mode = FillerMode::kOnline;
  TrajectoryFiller filler(online);
  for (int64_t k = 0; k < 3; ++k) filler.add_keyframe(10 * k, k);
  const auto before = filler.resolve(buffer);
  filler.on_keyframe_removed(buffer, 1);
  buffer.remove(1);
  const auto after = filler.resolve(buffer);
  ASSERT_EQ(after.size(), 3u);
  EXPECT_FALSE(after[1].keyframe);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_TRUE(at::allclose(before[k].cam_from_world, after[k].cam_from_world, 1e-6, 1e-6)) << k;
  }
}

TEST(SlamConfig, ShippedConfigsResolveAndBadValuesAreNamed) {
  const std::filesystem::path dir =
      std::filesystem::path(std::getenv("FSLAM_SOURCE_DIR") ? std::getenv("FSLAM_SOURCE_DIR") : ".") / "configs" /
      "slam";
  int64_t found = 0;
  for (const char* name : {"tum", "euroc", "eth3d", "7scenes", "tartanair", "demo", "classical"}) {
    const std::filesystem::path file = dir / (std::string(name) + ".yaml");
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    io::Config config(slam_config_defaults(), "defaults of 'slam'");
    config.merge_file(file);
    EXPECT_NO_THROW(slam_options_from_config(config)) << file;
    EXPECT_NO_THROW(reader_options_from_config(config)) << file;
    ++found;
  }
  EXPECT_EQ(found, 7);
  // The defaults document is the defaults of the structs: it reads back as them, and writes back as itself.
  const SlamConfig defaults = slam_config_from(io::Config(slam_config_defaults(), "defaults of 'slam'"));
  EXPECT_EQ(slam_config_table().yaml(defaults), slam_config_defaults());
  EXPECT_EQ(slam_config_table().yaml(SlamConfig{}), slam_config_defaults());
  EXPECT_EQ(defaults.input.height, 384);
  EXPECT_EQ(defaults.slam.frontend.proximity.thresh, FrontendOptions{}.proximity.thresh);
  // The benchmarks' image rules (DROID-SLAM's test scripts): TUM's stretch and border crop, EuRoC's rectified P_l,
  // ETH3D's area-preserving resize.
  const auto reader = [&](const char* name) {
    io::Config config(slam_config_defaults(), "defaults of 'slam'");
    config.merge_file(dir / (std::string(name) + ".yaml"));
    return reader_options_from_config(config);
  };
  const data::ReaderOptions tum = reader("tum");
  EXPECT_EQ(std::vector<int64_t>({tum.height, tum.width, tum.crop_y, tum.crop_x, tum.stride}),
            std::vector<int64_t>({240, 320, 8, 16, 2}));
  EXPECT_EQ(tum.resize, data::ResizeMode::kStretch);
  const data::ReaderOptions euroc = reader("euroc");
  ASSERT_TRUE(euroc.undistort_to && euroc.rectification);
  EXPECT_DOUBLE_EQ((*euroc.undistort_to)[0], 435.2046959714599);
  EXPECT_DOUBLE_EQ((*euroc.rectification)[8], 0.9999424675829176);
  EXPECT_EQ(euroc.resize, data::ResizeMode::kStretch);
  EXPECT_EQ(reader("eth3d").resize, data::ResizeMode::kArea);
  for (const char* override_text :
       {"input.crop_y=-8", "input.undistort_to=[1, 2]", "input.resize=fit", "input.height=100"}) {
    io::Config config(slam_config_defaults(), "defaults of 'slam'");
    config.apply_override(override_text);
    const std::string key = std::string(override_text).substr(0, std::string(override_text).find('='));
    try {
      reader_options_from_config(config);
      ADD_FAILURE() << override_text << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  io::Config bad(slam_config_defaults(), "defaults of 'slam'");
  bad.apply_override("slam.warmup=1");
  try {
    slam_options_from_config(bad);
    ADD_FAILURE() << "warmup 1 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("slam.warmup"), std::string::npos) << e.what();
  }
  // Keys of earlier versions are errors that name their replacement.
  try {
    io::Config renamed(slam_config_defaults(), "defaults of 'slam'", slam_renamed_keys());
    renamed.apply_override("frontend.thresh=12");
    ADD_FAILURE() << "frontend.thresh accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frontend.proximity.thresh"), std::string::npos) << e.what();
  }
  // The filler's keys: DROID-SLAM's defaults, overridable, and an unknown mode named.
  io::Config filler(slam_config_defaults(), "defaults of 'slam'");
  EXPECT_EQ(slam_options_from_config(filler).filler.mode, FillerMode::kAuto);
  EXPECT_TRUE(slam_options_from_config(filler).filler.motion_only);
  filler.apply_override("filler.motion_only=false");
  filler.apply_override("filler.mode=final");
  EXPECT_FALSE(slam_options_from_config(filler).filler.motion_only);
  EXPECT_EQ(slam_options_from_config(filler).filler.mode, FillerMode::kFinal);
  filler.apply_override("filler.mode=later");
  try {
    slam_options_from_config(filler);
    ADD_FAILURE() << "filler.mode later accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("filler.mode"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fslam::slam

namespace fslam::slam {
namespace {

// A CPU run on a machine with a GPU asks no CUDA allocator (the review of the CUDA paths, finding 2: it used to ask
// device 0's, uninitialised, and throw at the end of the run); which device a CUDA run asks: tests/device.
TEST(PeakMemory, ACpuRunAsksNoCudaAllocator) {
  EXPECT_EQ(peak_cuda_bytes(c10::Device(c10::kCPU)), -1);
}

}  // namespace
}  // namespace fslam::slam
