#include "residuals.h"

#include <gtest/gtest.h>

#include "ba_scene.h"
#include "fslam/geom/se3.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::ba {
namespace {

using fslam::testing::numeric_jacobian;
using fslam::testing::relative_error;

// A small generic problem (not a consistent scene): Jacobians hold everywhere, not only at the truth.
struct Small {
  at::Tensor poses, disps, intrinsics, ii, jj, target;
};

Small make_small(uint64_t seed) {
  at::manual_seed(seed);
  const int64_t n = 3, h = 6, w = 8;
  Small s;
  at::Tensor xi = at::zeros({1, n, 6}, at::kDouble);
  xi.narrow(-1, 0, 3).normal_(0.0, 0.15);
  xi.narrow(-1, 3, 3).normal_(0.0, 0.05);
  s.poses = geom::se3::exp(xi);
  // Smooth-ish inverse depth in [0.3, 0.8] so the back-projection stays in front.
  s.disps = 0.3 + 0.5 * at::rand({1, n, h, w}, at::kDouble);
  s.intrinsics = at::tensor({7.0, 6.5, 3.6, 2.4}, at::kDouble).repeat({1, n, 1});
  s.ii = at::tensor({0, 1, 2, 0, 1}, at::kLong);
  s.jj = at::tensor({1, 0, 0, 2, 2}, at::kLong);
  s.target = at::randn({1, 5, h, w, 2}, at::kDouble) + geom::pixel_grid(h, w, at::kDouble);
  return s;
}

// ∂prediction/∂ξ_f for every (edge, pixel, component), assembled from the per-edge analytic blocks.
at::Tensor analytic_pose_jacobian(const ResidualTerms& t, const Small& s, int64_t frame) {
  const at::Tensor is_i = (s.ii == frame).to(at::kDouble).view({1, -1, 1, 1, 1, 1});
  const at::Tensor is_j = (s.jj == frame).to(at::kDouble).view({1, -1, 1, 1, 1, 1});
  const at::Tensor mask = t.valid.unsqueeze(-1).unsqueeze(-1).to(at::kDouble);
  return ((t.jac_pose_i * is_i + t.jac_pose_j * is_j) * mask).reshape({-1, 6});
}

// ∂prediction/∂d_f (d_f flattened), diagonal in the pixel for edges leaving f.
at::Tensor analytic_disp_jacobian(const ResidualTerms& t, const Small& s, int64_t frame) {
  const int64_t e = s.ii.size(0), hw = s.disps.size(2) * s.disps.size(3);
  at::Tensor out = at::zeros({e, hw, 2, hw}, at::kDouble);
  const at::Tensor jd = (t.jac_disp * t.valid.unsqueeze(-1).to(at::kDouble)).reshape({e, hw, 2});
  for (int64_t k = 0; k < e; ++k) {
    if (s.ii[k].item<int64_t>() != frame) continue;
    for (int64_t p = 0; p < hw; ++p) out[k][p].select(-1, p).copy_(jd[k][p]);
  }
  return out.reshape({e * hw * 2, hw});
}

// ∂prediction/∂D_f (the sampled map of frame f, flattened) of the geometry rows, for edges into f: the bilinear
// corners' weights times ∂prediction/∂s.
at::Tensor analytic_map_jacobian(const ResidualTerms& t, const Small& s, int64_t frame) {
  const int64_t e = s.ii.size(0), hw = s.disps.size(2) * s.disps.size(3);
  at::Tensor out = at::zeros({e, hw, 2, hw}, at::kDouble);
  const at::Tensor js = (t.jac_sample * t.valid.unsqueeze(-1).to(at::kDouble)).reshape({e, hw, 2});
  const at::Tensor index = t.corner_index.reshape({e, hw, 4}), weight = t.corner_weight.reshape({e, hw, 4});
  for (int64_t k = 0; k < e; ++k) {
    if (s.jj[k].item<int64_t>() != frame) continue;
    for (int64_t p = 0; p < hw; ++p) {
      for (int64_t c = 0; c < 4; ++c) {
        out[k][p].select(-1, index[k][p][c].item<int64_t>()).add_(weight[k][p][c] * js[k][p]);
      }
    }
  }
  return out.reshape({e * hw * 2, hw});
}

at::Tensor masked(const at::Tensor& prediction, const at::Tensor& valid) {
  return (prediction * valid.unsqueeze(-1).to(at::kDouble)).reshape({-1});
}

enum class Family { kFlow, kGeometry };

ResidualTerms evaluate(Family family, const Small& s, const at::Tensor& poses, const at::Tensor& disps,
                       const at::Tensor& sampled) {
  return family == Family::kFlow ? flow_residual(poses, disps, s.intrinsics, s.ii, s.jj, s.target)
                                 : geometry_residual(poses, disps, s.intrinsics, s.ii, s.jj, sampled);
}

void check_jacobians(Family family, uint64_t seed) {
  const Small s = make_small(seed);
  const ResidualTerms base = evaluate(family, s, s.poses, s.disps, at::Tensor());
  ASSERT_GT(base.valid.sum().item<int64_t>(), 20) << "too few valid pixels for a meaningful check";
  // The linearisation holds the map D_j fixed (not its sample): so does the reference.
  const at::Tensor sampled = s.disps;
  for (int64_t frame = 0; frame < 3; ++frame) {
    auto of_pose = [&](const at::Tensor& xi) {
      at::Tensor delta = at::zeros({1, 3, 6}, at::kDouble);
      delta[0][frame].copy_(xi);
      const at::Tensor poses = geom::se3::retr(s.poses, delta);
      return masked(evaluate(family, s, poses, s.disps, sampled).prediction, base.valid);
    };
    const at::Tensor numeric = numeric_jacobian(of_pose, at::zeros({6}, at::kDouble), 1e-6);
    const at::Tensor analytic = analytic_pose_jacobian(base, s, frame);
    // Central differences in float64 with step 1e-6: truncation ~1e-12·|u'''|, rounding ~1e-10 relative.
    EXPECT_LT(relative_error(analytic, numeric), 1e-6) << "pose of frame " << frame;

    auto of_disp = [&](const at::Tensor& d) {
      at::Tensor disps = s.disps.clone();
      disps[0][frame].copy_(d.view({6, 8}));
      return masked(evaluate(family, s, s.poses, disps, sampled).prediction, base.valid);
    };
    const at::Tensor numeric_d = numeric_jacobian(of_disp, s.disps[0][frame].reshape({-1}), 1e-6);
    const at::Tensor analytic_d = analytic_disp_jacobian(base, s, frame);
    EXPECT_LT(relative_error(analytic_d, numeric_d), 1e-6) << "disp of frame " << frame;

    if (family == Family::kGeometry) {
      // The dependence on the sampled map's grid values (kept in the normal equations' gradient and diagonal).
      auto of_map = [&](const at::Tensor& m) {
        at::Tensor map = sampled.clone();
        map[0][frame].copy_(m.view({6, 8}));
        return masked(evaluate(family, s, s.poses, s.disps, map).prediction, base.valid);
      };
      const at::Tensor numeric_m = numeric_jacobian(of_map, sampled[0][frame].reshape({-1}), 1e-6);
      const at::Tensor analytic_m = analytic_map_jacobian(base, s, frame);
      ASSERT_GT(analytic_m.abs().sum().item<double>(), 0.0);
      EXPECT_LT(relative_error(analytic_m, numeric_m), 1e-6) << "map of frame " << frame;
    }
  }
}

TEST(BaResiduals, FlowJacobiansMatchCentralDifferences) {
  check_jacobians(Family::kFlow, 3);
  check_jacobians(Family::kFlow, 4);
}

TEST(BaResiduals, GeometryJacobiansMatchCentralDifferences) {
  check_jacobians(Family::kGeometry, 5);
  check_jacobians(Family::kGeometry, 6);
}

TEST(BaResiduals, ResidualIsTargetMinusPrediction) {
  const Small s = make_small(7);
  const ResidualTerms flow = flow_residual(s.poses, s.disps, s.intrinsics, s.ii, s.jj, s.target);
  EXPECT_LT((flow.residual - (s.target - flow.prediction)).abs().max().item<double>(), 1e-15);
  const ResidualTerms geo = geometry_residual(s.poses, s.disps, s.intrinsics, s.ii, s.jj);
  const at::Tensor grid = geom::pixel_grid(6, 8, at::kDouble);
  EXPECT_LT((geo.residual - (grid - geo.prediction)).abs().max().item<double>(), 1e-15);
}

// On a consistent scene the geometry residual vanishes up to the bilinear interpolation of D_j.
TEST(BaResiduals, GeometryResidualSmallOnConsistentScene) {
  testing::SceneOptions o;
  o.frames = 4;
  const testing::Scene s = testing::make_scene(o);
  const ResidualTerms geo = geometry_residual(s.poses, s.disps, s.intrinsics, s.ii, s.jj);
  const at::Tensor norm = at::where(geo.valid, geo.residual.norm(2, -1), at::zeros({}, at::kDouble));
  EXPECT_GT(geo.valid.sum().item<int64_t>(), s.valid.sum().item<int64_t>() / 2);
  EXPECT_LT(norm.max().item<double>(), 0.05);
  // A wrong depth in frame 1 makes it large on the edges into frame 1.
  const at::Tensor wrong = s.disps.clone();
  wrong[0][1].mul_(1.3);
  const ResidualTerms bad = geometry_residual(s.poses, wrong, s.intrinsics, s.ii, s.jj);
  const at::Tensor bad_norm = at::where(bad.valid, bad.residual.norm(2, -1), at::zeros({}, at::kDouble));
  EXPECT_GT(bad_norm.max().item<double>(), 0.3);
}

TEST(BaResiduals, BilinearSampleMatchesHandComputation) {
  const at::Tensor image =
      at::arange(12, at::kDouble).view({1, 1, 3, 4}) * at::arange(12, at::kDouble).view({1, 1, 3, 4});
  const at::Tensor coords = at::tensor({1.25, 0.5, 3.0, 2.0, -0.5, 0.0, 2.75, 1.5}, at::kDouble).view({1, 1, 1, 4, 2});
  const at::Tensor sampled = bilinear_sample(image, coords);
  auto v = [&](int y, int x) { return image[0][0][y][x].item<double>(); };
  const double expected0 = 0.5 * (0.75 * v(0, 1) + 0.25 * v(0, 2)) + 0.5 * (0.75 * v(1, 1) + 0.25 * v(1, 2));
  const double expected2 = 0.5 * v(0, 0);  // half of the weight falls outside (zero padding)
  const double expected3 = 0.5 * (0.25 * v(1, 2) + 0.75 * v(1, 3)) + 0.5 * (0.25 * v(2, 2) + 0.75 * v(2, 3));
  EXPECT_NEAR(sampled[0][0][0][0].item<double>(), expected0, 1e-12);
  EXPECT_NEAR(sampled[0][0][0][1].item<double>(), v(2, 3), 1e-12);
  EXPECT_NEAR(sampled[0][0][0][2].item<double>(), expected2, 1e-12);
  EXPECT_NEAR(sampled[0][0][0][3].item<double>(), expected3, 1e-12);
}

TEST(BaResiduals, LinearizationZeroesInvalidAndNonFiniteRows) {
  Small s = make_small(8);
  s.target[0][0][2][3][0] = std::numeric_limits<double>::quiet_NaN();
  at::Tensor weight = at::full({1, 5, 6, 8, 2}, 0.7, at::kDouble);
  weight[0][1][1][1][1] = std::numeric_limits<double>::infinity();
  BaOptions options;
  const Linearization lin = linearize(s.poses, s.disps, s.intrinsics, s.ii, s.jj, s.target, weight, options);
  ASSERT_EQ(lin.residual.size(-1), 4);
  for (const at::Tensor& t : {lin.residual, lin.weight, lin.jac_pose_i, lin.jac_pose_j, lin.jac_disp}) {
    EXPECT_TRUE(at::isfinite(t).all().item<bool>());
  }
  // The NaN target row has weight 0; the flow rows of invalid pixels too.
  EXPECT_EQ(lin.weight[0][0][2 * 8 + 3][0].item<double>(), 0.0);
  const at::Tensor invalid = ~lin.flow_valid.reshape({1, 5, 48});
  EXPECT_EQ((lin.weight.select(-1, 0) * invalid.to(at::kDouble)).abs().max().item<double>(), 0.0);
  // Flow rows are 0.001·ω, geometry rows 0.001·(1 − mean ω) where active.
  const at::Tensor valid = lin.flow_valid.reshape({1, 5, 48}) & at::isfinite(s.target).all(-1).reshape({1, 5, 48});
  EXPECT_NEAR(at::where(valid, lin.weight.select(-1, 0), at::zeros({}, at::kDouble)).max().item<double>(), 7e-4, 1e-15);
  const at::Tensor active = lin.geometry_active.reshape({1, 5, 48});
  ASSERT_GT(active.sum().item<int64_t>(), 0);
  const at::Tensor omega = at::where(at::isfinite(weight), weight, at::zeros({}, at::kDouble));
  const at::Tensor expected_geo = (1e-3 * (1.0 - omega.mean(-1))).reshape({1, 5, 48});
  EXPECT_LT((lin.weight.select(-1, 2) - at::where(active, expected_geo, at::zeros({}, at::kDouble)))
                .abs()
                .max()
                .item<double>(),
            1e-15);
  EXPECT_EQ(lin.weight[0][1][1 * 8 + 1][1].item<double>(), 0.0);
  // Gate: active rows have ‖r_geo‖ < τ.
  const at::Tensor geo_norm = lin.residual.narrow(-1, 2, 2).norm(2, -1);
  EXPECT_LT(at::where(active, geo_norm, at::zeros({}, at::kDouble)).max().item<double>(), options.geometry_tau);
}

// The fused CPU linearisation reproduces the ATen composite (flow and geometry rows, weights, Jacobians, masks).
TEST(BaResiduals, FusedLinearizationMatchesComposite) {
  testing::SceneOptions o;
  o.frames = 5;
  o.h = 12;
  o.w = 16;
  o.graph = testing::GraphKind::kRandom;
  const testing::Scene s = testing::make_scene(o);
  const auto [poses, disps] = testing::perturb(s, 1, 5, 0.02, 0.02, 0.05, 0.1);
  at::Tensor target = s.target.clone();
  target[0][1][3][4][0] = std::numeric_limits<double>::quiet_NaN();
  at::Tensor weight = s.weight.clone();
  weight[0][2][5][5][1] = std::numeric_limits<double>::quiet_NaN();
  // Pixels without flow weight: the fused pass leaves their flow rows' Jacobians at 0 (they add nothing to the
  // normal equations); the composite computes them. One pixel with one weighted row keeps both rows' Jacobians.
  weight.select(2, 7).select(2, 9).zero_();
  weight.narrow(3, 2, 3).zero_();
  weight[0][3][6][10][0] = 0.0;
  const at::Tensor unweighted =  // [1, E, hw, 1, 1] over the flow rows
      (weight.nan_to_num(0.0) == 0).all(-1).reshape({1, weight.size(1), -1, 1, 1});
  ASSERT_GT(unweighted.sum().item<int64_t>(), 100);
  const at::Tensor flow_rows = at::arange(4).lt(2).view({1, 1, 1, 4, 1});
  const auto without_unweighted_flow_rows = [&](const at::Tensor& jacobian) {
    const at::Tensor shaped = jacobian.dim() == 4 ? jacobian.unsqueeze(-1) : jacobian;
    return at::where(unweighted & flow_rows.narrow(3, 0, shaped.size(3)), at::zeros({}, shaped.options()), shaped);
  };
  for (const bool geometry : {false, true}) {
    BaOptions options;
    options.use_geometry = geometry;
    const Linearization a = linearize(poses, disps, s.intrinsics, s.ii, s.jj, target, weight, options);
    const Linearization b = linearize_fused(poses, disps, s.intrinsics, s.ii, s.jj, target, weight, options);
    EXPECT_TRUE(at::equal(a.flow_valid, b.flow_valid));
    if (geometry) {
      EXPECT_TRUE(at::equal(a.geometry_active, b.geometry_active));
      EXPECT_GT(a.geometry_active.sum().item<int64_t>(), 100);
    }
    // Both in float64; the composite takes other operation orders: ~1e-13 relative.
    EXPECT_LT(relative_error(b.residual, a.residual), 1e-10) << geometry;
    EXPECT_LT(relative_error(b.weight, a.weight), 1e-12);
    for (const auto& [fused, composite] : {std::pair{b.jac_pose_i, a.jac_pose_i}, std::pair{b.jac_pose_j, a.jac_pose_j},
                                           std::pair{b.jac_disp, a.jac_disp}}) {
      EXPECT_LT(relative_error(without_unweighted_flow_rows(fused), without_unweighted_flow_rows(composite)), 1e-10);
      EXPECT_TRUE(at::equal(without_unweighted_flow_rows(fused), fused.dim() == 4 ? fused.unsqueeze(-1) : fused))
          << "unweighted flow rows: no Jacobian";
    }
    if (geometry) {
      EXPECT_LT(relative_error(b.jac_sample, a.jac_sample), 1e-10);
      EXPECT_TRUE(at::equal(b.corner_index, a.corner_index));
      EXPECT_LT(relative_error(b.corner_weight, a.corner_weight), 1e-12);
    }
  }
}

// DROID-SLAM's rule for the flow rows (projective_transform_kernel: weight 0 only where Z < MIN_DEPTH): a pixel
// whose point is in front of camera j counts also when u_j leaves the image; the geometry rows still need u_j
// inside to sample D_j. The reference computes Z and u_j per pixel from the poses written out as matrices.
TEST(BaResiduals, FlowRowsCountInFrontOfTheCameraAlsoOutsideTheImage) {
  Small s = make_small(10);
  // Frame 1 turned by 0.5 rad about y and moved sideways: a good share of frame 0's pixels land outside frame 1.
  s.poses[0][1] = geom::se3::exp(at::tensor({0.3, 0.0, 0.0, 0.0, 0.5, 0.0}, at::kDouble));
  const at::Tensor weight = at::full({1, 5, 6, 8, 2}, 0.5, at::kDouble);
  BaOptions options;
  const Linearization torch = linearize(s.poses, s.disps, s.intrinsics, s.ii, s.jj, s.target, weight, options);
  const Linearization fused = linearize_fused(s.poses, s.disps, s.intrinsics, s.ii, s.jj, s.target, weight, options);
  const at::Tensor rel = geom::se3::matrix(geom::se3::mul(s.poses[0][1], geom::se3::inv(s.poses[0][0])));
  const double fx = 7.0, fy = 6.5, cx = 3.6, cy = 2.4;
  int64_t outside_in_front = 0;
  for (int64_t y = 0; y < 6; ++y) {
    for (int64_t x = 0; x < 8; ++x) {
      const double d = s.disps[0][0][y][x].item<double>();
      const double p[4] = {(x - cx) / fx, (y - cy) / fy, 1.0, d};
      double q[3];
      for (int r = 0; r < 3; ++r) {
        q[r] = 0;
        for (int k = 0; k < 4; ++k) q[r] += rel[r][k].item<double>() * p[k];
      }
      const bool in_front = q[2] > geom::kMinDepth;
      const double u = fx * q[0] / q[2] + cx, v = fy * q[1] / q[2] + cy;
      const bool inside = u >= 0 && u <= 7 && v >= 0 && v <= 5;
      outside_in_front += in_front && !inside;
      for (const Linearization* lin : {&torch, &fused}) {
        EXPECT_EQ(lin->flow_valid[0][0][y][x].item<bool>(), in_front) << x << "," << y;
        EXPECT_EQ(lin->weight[0][0][y * 8 + x][0].item<double>() > 0, in_front) << x << "," << y;
        if (!inside) {
          EXPECT_FALSE(lin->geometry_active[0][0][y][x].item<bool>()) << x << "," << y;
        }
      }
    }
  }
  EXPECT_GT(outside_in_front, 5) << "the scene must send in-front pixels out of the image";
}

TEST(BaResiduals, SelfEdgeIsAnError) {
  const Small s = make_small(9);
  const at::Tensor ii = at::tensor({0, 1}, at::kLong), jj = at::tensor({1, 1}, at::kLong);
  EXPECT_THROW(flow_residual(s.poses, s.disps, s.intrinsics, ii, jj, s.target.narrow(1, 0, 2)), fslam::Error);
}

}  // namespace
}  // namespace fslam::ba
