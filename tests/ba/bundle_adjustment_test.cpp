#include "fslam/ba/bundle_adjustment.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <iostream>
#include <limits>
#include <string>

#include "ba_scene.h"
#include "fslam/geom/se3.h"
#include "fslam/util/check.h"
#include "residuals.h"
#include "step_solve.h"
#include "system_assembly.h"
#include "system_layout.h"
#include "test_support.h"

namespace fslam::ba {
namespace {

using testing::GraphKind;
using testing::Scene;
using testing::SceneOptions;

BaProblem problem_of(const Scene& s, const at::Tensor& poses, const at::Tensor& disps, double eta = 1e-3) {
  BaProblem p;
  p.poses = poses;
  p.disps = disps;
  p.intrinsics = s.intrinsics;
  p.ii = s.ii;
  p.jj = s.jj;
  p.target = s.target;
  p.weight = s.weight;
  p.eta = at::full(disps.sizes(), eta, disps.options());
  return p;
}

struct ConvergenceCase {
  int64_t frames;
  GraphKind graph;
  bool geometry;
  Implementation implementation;
  uint64_t seed;
};

// Exact problems: from poses perturbed by ~3 cm / ~1.5° and inverse depths by 10–20 %, BA returns to the truth.
void check_convergence(const ConvergenceCase& c) {
  SceneOptions o;
  o.frames = c.frames;
  o.graph = c.graph;
  o.seed = c.seed;
  o.h = 16;
  o.w = 24;
  const Scene s = testing::make_scene(o);
  const auto [poses0, disps0] = testing::perturb(s, 2, c.seed + 100, 0.03, 0.026, 0.1, 0.2);
  const auto [t0, r0] = testing::pose_error(poses0, s.poses);
  ASSERT_GT(t0, 0.02);
  BaOptions options;
  // 16×24 grids have 1/8 of the pixels of the 48×64 SLAM grid: the constant damping shrinks with them (the
  // training default 0.1 would dominate this smaller reduced system and slow the convergence ~10×).
  options.ep = 1e-2;
  // Flow only, GN converges quadratically; with the geometry term the depth block is replaced by a diagonal that
  // dominates it (positive definite, fused_pixel.h pixel_terms) and the iteration converges linearly, more slowly
  // than with the plain diagonal (which could make the reduced system indefinite; docs/bi_ba.md).
  options.steps = c.geometry ? (c.frames > 6 ? 480 : 150) : 30;
  options.use_geometry = c.geometry;
  options.implementation = c.implementation;
  at::NoGradGuard no_grad;
  const BaResult result = bundle_adjust(problem_of(s, poses0, disps0), options);
  EXPECT_TRUE(result.summary.IsSolutionUsable());
  const auto [t, r] = testing::pose_error(result.poses, s.poses);
  EXPECT_LT(t, 1e-4) << result.summary.BriefReport();
  EXPECT_LT(r, 1e-4);
  const double d = testing::disp_rel_error(result.disps, s, testing::observed_pixels(s));
  EXPECT_LT(d, 1e-3);
  if (c.geometry) {
    EXPECT_GT(result.summary.active_geometry_pixels.back(), result.summary.valid_flow_pixels.back() / 2);
  }
  // Fixed poses never move (bit-identical).
  EXPECT_TRUE(at::equal(result.poses.narrow(1, 0, 2), s.poses.narrow(1, 0, 2)));
}

class BaConvergence : public ::testing::TestWithParam<ConvergenceCase> {};
TEST_P(BaConvergence, ReturnsToTheTruth) {
  check_convergence(GetParam());
}
INSTANTIATE_TEST_SUITE_P(Graphs, BaConvergence,
                         ::testing::Values(ConvergenceCase{6, GraphKind::kBand, false, Implementation::kTorch, 1},
                                           ConvergenceCase{6, GraphKind::kBand, true, Implementation::kTorch, 2},
                                           ConvergenceCase{10, GraphKind::kRandom, false, Implementation::kTorch, 3},
                                           ConvergenceCase{6, GraphKind::kBand, true, Implementation::kFused, 2},
                                           ConvergenceCase{10, GraphKind::kRandom, false, Implementation::kFused, 6}));

// Larger graphs with the geometry term (they drifted away from the truth while the geometry rows' dependence on
// D_j was left out of the gradient).
class BaConvergenceLargeGeometry : public ::testing::TestWithParam<ConvergenceCase> {};
TEST_P(BaConvergenceLargeGeometry, ReturnsToTheTruth) {
  check_convergence(GetParam());
}
INSTANTIATE_TEST_SUITE_P(Graphs, BaConvergenceLargeGeometry,
                         ::testing::Values(ConvergenceCase{8, GraphKind::kRandom, true, Implementation::kFused, 4},
                                           ConvergenceCase{12, GraphKind::kBand, true, Implementation::kFused, 5}));

// Started at the truth, the iteration stays there: the truth is not an exact zero of the geometry residual (the
// bilinear sample of D_j interpolates a smooth, non-bilinear field: ~5e-4 grid px rms), but the fixed point of the
// iteration is the objective's minimiser next to it, and each step lowers the cost.
TEST(BundleAdjustment, GeometryTermStaysAtTheTruth) {
  SceneOptions o;
  o.frames = 12;
  o.seed = 5;
  o.h = 16;
  o.w = 24;
  const Scene s = testing::make_scene(o);
  BaOptions options;
  options.ep = 1e-2;
  options.steps = 30;
  options.implementation = Implementation::kFused;
  at::NoGradGuard no_grad;
  const BaResult result = bundle_adjust(problem_of(s, s.poses, s.disps), options);
  const auto [t, r] = testing::pose_error(result.poses, s.poses);
  EXPECT_LT(t, 1e-4);
  EXPECT_LT(r, 1e-4);
  EXPECT_LT(testing::disp_rel_error(result.disps, s, testing::observed_pixels(s)), 1e-3);
  for (size_t k = 1; k < result.summary.cost.size(); ++k) {
    EXPECT_LE(result.summary.cost[k], result.summary.cost[k - 1] * (1 + 1e-9)) << "step " << k;
  }
}

// The step summary (cost Σ ω·r², valid flow and active geometry pixels) the fused CPU path sums edge by edge in
// float64 equals ATen's reductions over the same linearisation, with the geometry term and without, and does not
// depend on the thread count.
TEST(BundleAdjustment, TheStepSummaryMatchesTheLinearisationsReductions) {
  SceneOptions o;
  o.frames = 6;
  o.seed = 7;
  o.h = 16;
  o.w = 24;
  const Scene s = testing::make_scene(o);
  const auto [poses0, disps0] = testing::perturb(s, 2, 107, 0.03, 0.026, 0.1, 0.2);
  at::NoGradGuard no_grad;
  for (const bool geometry : {false, true}) {
    BaOptions options;
    options.steps = 1;
    options.use_geometry = geometry;
    options.implementation = Implementation::kFused;
    const BaProblem problem = problem_of(s, poses0, disps0);
    const Linearization lin = linearize_fused(problem.poses, problem.disps, problem.intrinsics, problem.ii, problem.jj,
                                              problem.target, problem.weight, options);
    const double cost = (lin.weight.to(at::kDouble) * lin.residual.to(at::kDouble).square()).sum().item<double>();
    const int64_t valid = lin.flow_valid.sum().item<int64_t>();
    const int64_t active = geometry ? lin.geometry_active.sum().item<int64_t>() : 0;
    ASSERT_GT(cost, 0.0);
    ASSERT_GT(valid, 0);
    if (geometry) {
      ASSERT_GT(active, 0);
    }
    const int threads = at::get_num_threads();
    for (const int n : {1, 2}) {
      at::set_num_threads(n);
      const BaResult result = bundle_adjust(problem, options);
      ASSERT_EQ(result.summary.cost.size(), 1u);
      EXPECT_NEAR(result.summary.cost[0], cost, 1e-12 * cost) << "geometry " << geometry << ", threads " << n;
      EXPECT_EQ(result.summary.valid_flow_pixels[0], valid);
      EXPECT_EQ(result.summary.active_geometry_pixels[0], active);
    }
    at::set_num_threads(threads);
  }
}

// Cross-view depth consistency (docs/bi_ba.md): over the valid pixels u of the edges leaving `frame` inside `box`,
// mean |d_j(X) − D_j(u_j)| / D_j(u_j), where d_j(X) is the inverse depth in camera j of the point that pixel u of
// frame i reconstructs (X_w / X_z of X = T_ji·π⁻¹(u, d_i)) and D_j(u_j) frame j's own map sampled where X lands.
double cross_view_inconsistency(const Scene& s, const at::Tensor& poses, const at::Tensor& disps, int64_t frame,
                                const at::Tensor& box) {
  const geom::EdgeProjection p = geom::project_edges(poses, disps, s.intrinsics, s.ii, s.jj, false);
  const at::Tensor d_in_j = p.points.select(-1, 3) / p.points.select(-1, 2);
  const at::Tensor sampled = bilinear_sample(disps.index_select(1, s.jj), p.coords);
  const at::Tensor rel = (d_in_j - sampled).abs() / sampled.clamp_min(1e-6);
  const at::Tensor from_frame = (s.ii == frame).view({1, -1, 1, 1});
  const at::Tensor use = p.valid & from_frame & box.unsqueeze(0).unsqueeze(0);
  return (at::where(use, rel, at::zeros_like(rel)).sum() / use.sum().clamp_min(1)).item<double>();
}

// The geometry term earns its place: a translating camera, the flow of the edges leaving frame 3 shifted by 1.5 px
// in a box where ω is low (0.05); with the geometry term the depths there stay consistent with the other views.
TEST(BundleAdjustment, GeometryTermImprovesCrossViewConsistency) {
  SceneOptions o;
  o.frames = 7;
  o.h = 16;
  o.w = 24;
  o.seed = 71;
  const Scene s = testing::make_scene(o);
  at::Tensor box = at::zeros({o.h, o.w}, at::kBool);
  box.narrow(0, 4, 8).narrow(1, 8, 8).fill_(true);
  const at::Tensor from3 = (s.ii == 3).view({1, -1, 1, 1, 1});
  const at::Tensor region = from3 & box.view({1, 1, o.h, o.w, 1});
  Scene corrupted = s;
  corrupted.target = at::where(region, s.target + 1.5, s.target);
  corrupted.weight = at::where(region, at::full_like(s.weight, 0.05), s.weight);
  double inconsistency[2];
  double depth_error[2];
  for (const bool geometry : {false, true}) {
    BaOptions options;
    options.use_geometry = geometry;
    options.ep = 1e-2;
    options.steps = 8;
    at::NoGradGuard no_grad;
    const BaResult r = bundle_adjust(problem_of(corrupted, s.poses, s.disps), options);
    inconsistency[geometry] = cross_view_inconsistency(s, r.poses, r.disps, 3, box);
    const at::Tensor rel = ((r.disps[0][3] - s.disps[0][3]).abs() / s.disps[0][3]);
    depth_error[geometry] = at::where(box, rel, at::zeros_like(rel)).sum().item<double>() / box.sum().item<double>();
  }
  RecordProperty("inconsistency_flow_only", std::to_string(inconsistency[0]));
  RecordProperty("inconsistency_bi_consistent", std::to_string(inconsistency[1]));
  std::cout << "cross-view inconsistency in the box: flow only " << inconsistency[0] << ", with geometry "
            << inconsistency[1] << "; mean depth error " << depth_error[0] << " vs " << depth_error[1] << "\n";
  EXPECT_LT(inconsistency[1], 0.5 * inconsistency[0]);
  EXPECT_LT(depth_error[1], depth_error[0]);
}

// A small problem for the gradient, determinism and degenerate-input checks.
Scene small_scene(uint64_t seed, at::ScalarType dtype = at::kDouble) {
  SceneOptions o;
  o.frames = 4;
  o.h = 8;
  o.w = 10;
  o.band = 1;
  o.seed = seed;
  o.dtype = dtype;
  return testing::make_scene(o);
}

// dL/d(target, ω, η) through two BA steps for L = Σ c·(poses, disps), by autograd and by central differences on
// a sample of the entries.
TEST(BundleAdjustment, GradientsThroughTwoStepsMatchFiniteDifferences) {
  const Scene s = small_scene(11);
  const auto [poses0, disps0] = testing::perturb(s, 1, 12, 0.01, 0.01, 0.05, 0.1);
  BaOptions options;
  options.fixed_poses = 1;
  options.steps = 2;
  options.ep = 1e-2;
  at::manual_seed(13);
  const at::Tensor c_poses = at::randn(s.poses.sizes(), at::kDouble);
  const at::Tensor c_disps = at::randn(s.disps.sizes(), at::kDouble);
  const at::Tensor eta0 = at::full(s.disps.sizes(), 0.05, at::kDouble);
  auto loss = [&](const at::Tensor& target, const at::Tensor& weight, const at::Tensor& eta) {
    BaProblem p = problem_of(s, poses0, disps0);
    p.target = target;
    p.weight = weight;
    p.eta = eta;
    const BaResult r = bundle_adjust(p, options);
    return (r.poses * c_poses).sum() + (r.disps * c_disps).sum();
  };
  const at::Tensor target = s.target.clone().set_requires_grad(true);
  const at::Tensor weight = s.weight.clone().set_requires_grad(true);
  const at::Tensor eta = eta0.clone().set_requires_grad(true);
  const at::Tensor l = loss(target, weight, eta);
  const auto grads = torch::autograd::grad({l}, {target, weight, eta});
  const at::Tensor inputs[3] = {s.target, s.weight, eta0};
  const char* names[3] = {"target", "weight", "eta"};
  for (int which = 0; which < 3; ++which) {
    // Entries with the largest gradients (where a wrong backward would show) plus random ones.
    const at::Tensor g = grads[which].reshape(-1);
    ASSERT_TRUE(at::isfinite(g).all().item<bool>()) << names[which];
    ASSERT_GT(g.abs().max().item<double>(), 0.0) << names[which] << " receives no gradient";
    std::vector<int64_t> entries;
    const at::Tensor top = std::get<1>(g.abs().topk(2));
    for (int64_t k = 0; k < 2; ++k) entries.push_back(top[k].item<int64_t>());
    for (int64_t k = 0; k < 2; ++k) entries.push_back(at::randint(g.numel(), {1}, at::kLong).item<int64_t>());
    for (int64_t entry : entries) {
      const double step = 1e-6;
      at::Tensor args[3] = {inputs[0].clone(), inputs[1].clone(), inputs[2].clone()};
      args[which].view(-1)[entry] += step;
      const double plus = loss(args[0], args[1], args[2]).item<double>();
      args[which].view(-1)[entry] -= 2 * step;
      const double minus = loss(args[0], args[1], args[2]).item<double>();
      const double numeric = (plus - minus) / (2 * step);
      // float64 central differences of a smooth map: ~1e-8 relative to the largest gradient.
      EXPECT_NEAR(g[entry].item<double>(), numeric, 1e-6 * std::max(1.0, g.abs().max().item<double>()))
          << names[which] << " entry " << entry;
    }
  }
}

BaResult run_fused(const Scene& s, const at::Tensor& poses, const at::Tensor& disps, int threads,
                   Implementation implementation) {
  const int before = at::get_num_threads();
  at::set_num_threads(threads);
  BaOptions options;
  options.implementation = implementation;
  options.steps = 3;
  at::NoGradGuard no_grad;
  BaResult r = bundle_adjust(problem_of(s, poses, disps), options);
  at::set_num_threads(before);
  return r;
}

TEST(BundleAdjustment, FusedIsBitIdenticalAcrossRunsAndThreadCounts) {
  SceneOptions o;
  o.frames = 6;
  o.h = 12;
  o.w = 16;
  o.seed = 21;
  o.dtype = at::kFloat;
  const Scene s = testing::make_scene(o);
  const auto [poses0, disps0] = testing::perturb(s, 2, 22, 0.02, 0.02, 0.1, 0.2);
  const BaResult a = run_fused(s, poses0, disps0, 1, Implementation::kFused);
  const BaResult b = run_fused(s, poses0, disps0, 2, Implementation::kFused);
  const BaResult c = run_fused(s, poses0, disps0, 2, Implementation::kFused);
  EXPECT_TRUE(at::equal(a.poses, b.poses));
  EXPECT_TRUE(at::equal(a.disps, b.disps));
  EXPECT_TRUE(at::equal(b.poses, c.poses));
  EXPECT_TRUE(at::equal(b.disps, c.disps));
}

// The torch implementation is made of LibTorch operators, whose reductions split their sums by the thread count
// (at::parallel_reduce) above a grain size: bit-identical run to run at one thread count (with the thread settings
// of fslam, tests/support/fixed_threads.cpp), and across thread counts equal to float32 rounding only.
TEST(BundleAdjustment, TorchRepeatsBitForBitAtOneThreadCountAndAgreesAcrossCounts) {
  SceneOptions o;
  o.frames = 6;
  o.h = 12;
  o.w = 16;
  o.seed = 23;
  o.dtype = at::kFloat;
  const Scene s = testing::make_scene(o);
  const auto [poses0, disps0] = testing::perturb(s, 2, 24, 0.02, 0.02, 0.1, 0.2);
  const BaResult a = run_fused(s, poses0, disps0, 1, Implementation::kTorch);
  const BaResult b = run_fused(s, poses0, disps0, 2, Implementation::kTorch);
  const BaResult c = run_fused(s, poses0, disps0, 2, Implementation::kTorch);
  EXPECT_TRUE(at::equal(b.poses, c.poses));
  EXPECT_TRUE(at::equal(b.disps, c.disps));
  // Three float32 Gauss-Newton steps of a well-conditioned 6-frame problem: rounding of the sums over the 192
  // pixels of each of the edges, amplified by the solve, stays far below 1e-4 of the values.
  EXPECT_TRUE(at::allclose(a.poses, b.poses, 0, 1e-4));
  EXPECT_TRUE(at::allclose(a.disps, b.disps, 0, 1e-4 * b.disps.abs().max().item<double>()));
}

// reset_disp_above (DROID-SLAM geom/ba.py, training): with every weight 0 and η = 1 the step is Δd = 0, so the
// rule alone acts: 0.5 stays, 12 > 10 becomes 0 and is then clamped to min_disp; off (0), 12 stays.
TEST(BundleAdjustment, InverseDepthsAboveTheResetThresholdRestartFromMinDisp) {
  SceneOptions o;
  o.frames = 3;
  const Scene s = testing::make_scene(o);
  at::Tensor disps = at::full(s.disps.sizes(), 0.5, s.disps.options());
  disps[0][2][3][4] = 12.0;
  BaProblem problem = problem_of(s, s.poses, disps, 1.0);
  problem.weight = at::zeros_like(s.weight);
  for (const Implementation implementation : {Implementation::kTorch, Implementation::kFused}) {
    BaOptions options;
    options.implementation = implementation;
    options.use_geometry = false;
    options.reset_disp_above = 10.0;
    at::NoGradGuard no_grad;
    const BaResult reset = bundle_adjust(problem, options);
    EXPECT_DOUBLE_EQ(reset.disps[0][2][3][4].item<double>(), options.min_disp);
    EXPECT_TRUE(at::allclose(reset.disps[0][0], disps[0][0], 0, 1e-12));
    options.reset_disp_above = 0.0;
    EXPECT_DOUBLE_EQ(bundle_adjust(problem, options).disps[0][2][3][4].item<double>(), 12.0);
  }
  BaOptions bad;
  bad.reset_disp_above = -1.0;
  EXPECT_THROW(bad.check(), fslam::Error);
}

// DROID-SLAM's motion_only BA: with the true depths held, perturbed poses return to the truth, the depths come back
// bit for bit, and one step is the Gauss–Newton step of the poses alone, x = (H + diag(ep + lm·H_kk))⁻¹·v with H
// and v summed here from the linearisation's rows (no Schur complement).
TEST(BundleAdjustment, MotionOnlyMovesThePosesAndKeepsEveryDepth) {
  SceneOptions o;
  o.frames = 4;
  const Scene s = testing::make_scene(o);
  const at::Tensor poses0 = testing::perturb(s, 1, 52, 0.02, 0.02, 0.0, 0.0).first;
  BaProblem problem = problem_of(s, poses0, s.disps, 1.0);
  for (const Implementation implementation : {Implementation::kTorch, Implementation::kFused}) {
    BaOptions options;
    options.implementation = implementation;
    options.motion_only = true;
    options.use_geometry = false;
    options.fixed_poses = 1;
    options.steps = 1;
    at::NoGradGuard no_grad;
    const BaResult one = bundle_adjust(problem, options);
    EXPECT_TRUE(at::equal(one.disps, s.disps));
    // The reference step from the rows.
    const Linearization lin = linearize(poses0, s.disps, s.intrinsics, s.ii, s.jj, s.target, s.weight, options);
    const int64_t p = o.frames - 1;
    at::Tensor h = at::zeros({6 * p, 6 * p}, at::kDouble), v = at::zeros({6 * p}, at::kDouble);
    for (int64_t e = 0; e < s.ii.size(0); ++e) {
      const int64_t fi = s.ii[e].item<int64_t>() - 1, fj = s.jj[e].item<int64_t>() - 1;
      const at::Tensor w = lin.weight[0][e].reshape({-1});  // [hw·R]
      const at::Tensor r = lin.residual[0][e].reshape({-1});
      const at::Tensor ji = lin.jac_pose_i[0][e].reshape({-1, 6}), jj = lin.jac_pose_j[0][e].reshape({-1, 6});
      for (const auto& [a, ja] : {std::pair{fi, ji}, std::pair{fj, jj}}) {
        if (a < 0) continue;
        v.narrow(0, 6 * a, 6).add_(at::matmul(ja.t(), w * r));
        for (const auto& [b, jb] : {std::pair{fi, ji}, std::pair{fj, jj}}) {
          if (b >= 0) h.narrow(0, 6 * a, 6).narrow(1, 6 * b, 6).add_(at::matmul(ja.t() * w, jb));
        }
      }
    }
    h = h + at::diag(options.ep + options.lm * at::diag(h));
    const at::Tensor x = at::linalg_solve(h, v).view({1, p, 6});
    const at::Tensor expected = geom::se3::retr(poses0.narrow(1, 1, p), x);
    EXPECT_TRUE(at::allclose(one.poses.narrow(1, 1, p), expected, 1e-9, 1e-10)) << implementation_name(implementation);
    options.steps = 8;
    const BaResult converged = bundle_adjust(problem, options);
    EXPECT_TRUE(at::equal(converged.disps, s.disps));
    EXPECT_LT((converged.poses - s.poses).abs().max().item<double>(), 1e-4) << implementation_name(implementation);
  }
}

// The two implementations build the same reduced system and take the same steps.
TEST(BundleAdjustment, FusedAgreesWithTorch) {
  for (const at::ScalarType dtype : {at::kFloat, at::kDouble}) {
    for (const bool geometry : {false, true}) {
      SceneOptions o;
      o.frames = 7;
      o.h = 16;
      o.w = 24;
      o.graph = GraphKind::kRandom;
      o.seed = 31;
      o.dtype = dtype;
      Scene s = testing::make_scene(o);
      // A third of the pixels without flow weight (as a classical flow's texture gate leaves them), whose flow rows
      // the fused linearisation gives no Jacobians, and one pixel with one weighted row.
      at::Tensor weight = s.weight.clone();
      weight.masked_fill_((at::arange(o.h * o.w).reshape({o.h, o.w}) % 3 == 0).view({1, 1, o.h, o.w, 1}), 0.0);
      weight[0][0][1][1][0] = 0.0;
      s.weight = weight;
      const auto [poses0, disps0] = testing::perturb(s, 2, 32, 0.02, 0.02, 0.1, 0.2);
      BaOptions options;
      options.use_geometry = geometry;
      at::NoGradGuard no_grad;
      const at::Tensor eta = at::full(disps0.sizes(), 0.01, disps0.options());
      const Linearization lin = linearize(poses0, disps0, s.intrinsics, s.ii, s.jj, s.target, s.weight, options);
      const SystemLayout layout = make_layout(s.ii, s.jj, o.frames, 2, geometry);
      const ReducedSystem a = assemble_torch(lin, eta, layout, options);
      const ReducedSystem b = assemble_fused(lin, eta, layout, options);
      // float32 sums (torch) against float64 sums (fused) over ~10⁴ terms: ~1e-6 relative.
      using fslam::testing::relative_error;
      EXPECT_LT(relative_error(a.s_blocks, b.s_blocks), 1e-4) << "geometry " << geometry << " " << dtype;
      EXPECT_LT(relative_error(a.rhs, b.rhs), 1e-4);
      EXPECT_LT(relative_error(a.e_blocks, b.e_blocks), 1e-4);
      EXPECT_LT(relative_error(a.inv_c, b.inv_c), 1e-4);
      EXPECT_LT(relative_error(a.w_disp, b.w_disp), 1e-4);
      // The solutions: S = H − E·C⁻¹·Eᵀ cancels, so float32 assembly errors (1e-6 of the blocks) grow to ~5e-4 of
      // the update; in float64 both implementations agree to ~1e-10.
      const double tolerance = dtype == at::kDouble ? 1e-4 : 3e-3;
      const StepSolution da = solve_dense(a, layout, options), db = solve_sparse(b, layout, options);
      EXPECT_LT(relative_error(da.dx, db.dx), tolerance);
      EXPECT_LT(relative_error(da.dz, db.dz), tolerance);
      BaOptions fused = options;
      fused.implementation = Implementation::kFused;
      const BaResult ra = bundle_adjust(problem_of(s, poses0, disps0), options);
      const BaResult rb = bundle_adjust(problem_of(s, poses0, disps0), fused);
      EXPECT_LT(relative_error(ra.poses, rb.poses), tolerance);
      EXPECT_LT(relative_error(ra.disps, rb.disps), tolerance);
    }
  }
}

// The depth right-hand side w of the normal equations is the objective's exact gradient, including the geometry
// rows' dependence on the depths of frame jj[e] that they sample: −½·∂/∂d of Σ W·r² (W, validity and gates held
// at the linearisation point), by autograd through the bilinear sample. On a symmetric and on an asymmetric graph
// (whose geometry rows need E blocks of their own), and the fused assembly agrees.
TEST(BundleAdjustment, DepthRightHandSideIsTheObjectiveGradient) {
  const Scene s = small_scene(81);
  const auto [poses0, disps0] = testing::perturb(s, 1, 82, 0.01, 0.01, 0.05, 0.1);
  for (const bool symmetric : {true, false}) {
    // The asymmetric graph has 1 → 2 without 2 → 1: its geometry rows need the block (pose 1, frame 2).
    const at::Tensor ii = symmetric ? s.ii : at::tensor({0, 1, 1, 2, 3}, at::kLong);
    const at::Tensor jj = symmetric ? s.jj : at::tensor({1, 0, 2, 3, 2}, at::kLong);
    const geom::EdgeProjection truth = geom::project_edges(s.poses, s.disps, s.intrinsics, ii, jj, false);
    const at::Tensor weight = 0.5 + 0.5 * at::rand(truth.coords.sizes(), at::kDouble);
    BaOptions options;
    options.fixed_poses = 1;
    const Linearization lin = linearize(poses0, disps0, s.intrinsics, ii, jj, truth.coords, weight, options);
    ASSERT_GT(lin.geometry_active.sum().item<int64_t>(), 20);
    const SystemLayout layout = make_layout(ii, jj, 4, options.fixed_poses, true);
    const ReducedSystem system = assemble_torch(lin, at::Tensor(), layout, options);

    const at::Tensor disps = disps0.clone().set_requires_grad(true);
    const ResidualTerms flow = flow_residual(poses0, disps, s.intrinsics, ii, jj, truth.coords);
    const ResidualTerms geo = geometry_residual(poses0, disps, s.intrinsics, ii, jj);
    const at::Tensor r = at::cat({flow.residual, geo.residual}, -1).reshape(lin.weight.sizes());
    const at::Tensor w = lin.weight.detach();
    const at::Tensor cost = (w * at::where(w > 0, r, at::zeros_like(r)).pow(2)).sum();
    const at::Tensor gradient = torch::autograd::grad({cost}, {disps})[0].reshape(system.w_disp.sizes());
    using fslam::testing::relative_error;
    EXPECT_LT(relative_error(system.w_disp, -0.5 * gradient), 1e-10) << "symmetric " << symmetric;

    const ReducedSystem fused = assemble_fused(lin, at::Tensor(), layout, options);
    EXPECT_LT(relative_error(fused.w_disp, system.w_disp), 1e-10) << "symmetric " << symmetric;
    EXPECT_LT(relative_error(fused.inv_c, system.inv_c), 1e-10);
    EXPECT_LT(relative_error(fused.e_blocks, system.e_blocks), 1e-10);
    EXPECT_LT(relative_error(fused.s_blocks, system.s_blocks), 1e-10);
    EXPECT_LT(relative_error(fused.rhs, system.rhs), 1e-10);
  }
}

void expect_finite_and_fixed(const BaResult& r, const at::Tensor& poses0, int64_t fixed) {
  EXPECT_TRUE(at::isfinite(r.poses).all().item<bool>());
  EXPECT_TRUE(at::isfinite(r.disps).all().item<bool>());
  EXPECT_GE(r.disps.min().item<double>(), 1e-3);
  EXPECT_TRUE(at::equal(r.poses.narrow(1, 0, fixed), poses0.narrow(1, 0, fixed)));
}

class BaDegenerate : public ::testing::TestWithParam<Implementation> {};

TEST_P(BaDegenerate, InputsGiveFiniteOutputsOrClearErrors) {
  const Scene s = small_scene(41, at::kFloat);
  const auto [poses0, disps0] = testing::perturb(s, 2, 42, 0.01, 0.01, 0.05, 0.1);
  BaOptions options;
  options.implementation = GetParam();
  at::NoGradGuard no_grad;
  {  // zero weights: nothing to fit, the state stays.
    BaProblem p = problem_of(s, poses0, disps0, 0.0);
    p.weight = at::zeros_like(s.weight);
    const BaResult r = bundle_adjust(p, options);
    expect_finite_and_fixed(r, poses0, 2);
    EXPECT_LT((r.poses - poses0).abs().max().item<double>(), 1e-6);
  }
  {  // NaN in the flow targets and weights.
    BaProblem p = problem_of(s, poses0, disps0);
    p.target = s.target.clone();
    p.target.narrow(2, 0, 3).fill_(std::numeric_limits<float>::quiet_NaN());
    p.weight = s.weight.clone();
    p.weight.narrow(3, 0, 2).fill_(std::numeric_limits<float>::quiet_NaN());
    expect_finite_and_fixed(bundle_adjust(p, options), poses0, 2);
  }
  {  // every point behind the camera (frame 3 turned around).
    at::Tensor poses = poses0.clone();
    poses[0][3] =
        geom::se3::mul(geom::se3::exp(at::tensor({0.0, 0.0, 0.0, 0.0, 3.14159, 0.0}, at::kFloat)), poses0[0][3]);
    expect_finite_and_fixed(bundle_adjust(problem_of(s, poses, disps0), options), poses, 2);
  }
  {  // inverse depth 0 (points at infinity) everywhere.
    expect_finite_and_fixed(bundle_adjust(problem_of(s, poses0, at::zeros_like(disps0)), options), poses0, 2);
  }
  {  // coinciding frames: frame 3 at frame 2's pose (zero baseline on edges 2↔3).
    at::Tensor poses = poses0.clone();
    poses[0][3] = poses0[0][2];
    expect_finite_and_fixed(bundle_adjust(problem_of(s, poses, disps0), options), poses, 2);
  }
  {  // all poses fixed: depths only.
    BaOptions all_fixed = options;
    all_fixed.fixed_poses = 4;
    const BaResult r = bundle_adjust(problem_of(s, poses0, disps0), all_fixed);
    EXPECT_TRUE(at::equal(r.poses, poses0));
    EXPECT_TRUE(at::isfinite(r.disps).all().item<bool>());
  }
  {  // clear errors
    BaProblem p = problem_of(s, poses0, disps0);
    p.ii = at::tensor({0, 1}, at::kLong);
    p.jj = at::tensor({1, 1}, at::kLong);
    p.target = s.target.narrow(1, 0, 2);
    p.weight = s.weight.narrow(1, 0, 2);
    EXPECT_THROW(bundle_adjust(p, options), fslam::Error);
    BaProblem q = problem_of(s, poses0, disps0);
    q.poses = poses0.clone();
    q.poses[0][1][0] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(bundle_adjust(q, options), fslam::Error);
    BaProblem w = problem_of(s, poses0, disps0);
    w.weight = s.weight.narrow(2, 0, 4);
    EXPECT_THROW(bundle_adjust(w, options), fslam::Error);
  }
}

INSTANTIATE_TEST_SUITE_P(Implementations, BaDegenerate,
                         ::testing::Values(Implementation::kTorch, Implementation::kFused));

TEST(BundleAdjustment, FailedFactorisationGivesZeroUpdateAndFlag) {
  const Scene s = small_scene(51, at::kFloat);
  BaOptions options;
  options.ep = 0.0;
  options.lm = 0.0;
  at::NoGradGuard no_grad;
  for (const Implementation impl : {Implementation::kTorch, Implementation::kFused}) {
    options.implementation = impl;
    BaProblem p = problem_of(s, s.poses, s.disps);
    p.weight = at::zeros_like(s.weight);  // S = 0 without damping: not positive definite
    const BaResult r = bundle_adjust(p, options);
    EXPECT_EQ(r.summary.failed_steps, options.steps);
    EXPECT_FALSE(r.summary.IsSolutionUsable());
    EXPECT_TRUE(at::equal(r.poses, s.poses));
  }
}

TEST(BundleAdjustment, FusedRefusesAutogradAndOptionsAreChecked) {
  const Scene s = small_scene(61, at::kFloat);
  BaOptions options;
  options.implementation = Implementation::kFused;
  BaProblem p = problem_of(s, s.poses, s.disps);
  p.target = s.target.clone().set_requires_grad(true);
  EXPECT_THROW(bundle_adjust(p, options), fslam::Error);
  BaOptions bad;
  bad.steps = 0;
  EXPECT_THROW(bad.check(), fslam::Error);
  bad = BaOptions();
  bad.geometry_tau = 0.0;
  try {
    bad.check();
    ADD_FAILURE() << "geometry_tau = 0 accepted";
  } catch (const fslam::Error& e) {
    EXPECT_NE(std::string(e.what()).find("geometry_tau"), std::string::npos) << e.what();
  }
  bad = BaOptions();
  bad.ep = -1.0;
  EXPECT_THROW(bad.check(), fslam::Error);
  EXPECT_EQ(parse_implementation("fused"), Implementation::kFused);
  EXPECT_THROW(parse_implementation("cuda"), fslam::Error);
}

}  // namespace
}  // namespace fslam::ba
