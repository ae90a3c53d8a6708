#include "fslam/slam/robust_reweighting.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "../ba/ba_scene.h"
#include "fslam/ba/bundle_adjustment.h"
#include "fslam/geom/projective.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

// The IRLS weight written out per pixel: r = ‖target − coords‖, c = max(floor, 2.385 · median(r) / 1.1774) over the
// edge's pixels with weight > 0 and a projection, factor 1 / (1 + (r/c)²); no projection: factor 1.
TEST(CauchyReweighting, MatchesTheLossWeightWithEachEdgesMedianScale) {
  at::manual_seed(3);
  const int64_t e = 3, h = 4, w = 5;
  const at::Tensor coords = at::rand({1, e, h, w, 2}) * 10;
  at::Tensor target = coords + at::randn({1, e, h, w, 2}) * 0.8;
  at::Tensor weight = at::rand({1, e, h, w, 1}).expand({1, e, h, w, 2}).contiguous();
  weight.index_put_({0, 0, 0}, 0.0);  // unconfident pixels: not in the median
  weight.index_put_({0, 2}, 0.0);     // an edge without a confident pixel
  at::Tensor with_hole = coords.clone();
  with_hole.index_put_({0, 1, 2, 3}, std::numeric_limits<float>::quiet_NaN());  // behind the camera
  target.index_put_({0, 1, 1, 1}, target.index({0, 1, 1, 1}) + 40.0);           // an outlier
  const double floor = 0.3;
  const at::Tensor result = cauchy_reweighted(weight, target, with_hole, floor);
  ASSERT_EQ(result.sizes(), weight.sizes());

  const auto wa = weight.accessor<float, 5>(), ta = target.accessor<float, 5>(), ca = with_hole.accessor<float, 5>(),
             ra = result.accessor<float, 5>();
  for (int64_t k = 0; k < e; ++k) {
    std::vector<double> measured;
    auto residual = [&](int64_t y, int64_t x) {
      return std::hypot(double{ta[0][k][y][x][0]} - ca[0][k][y][x][0], double{ta[0][k][y][x][1]} - ca[0][k][y][x][1]);
    };
    for (int64_t y = 0; y < h; ++y)
      for (int64_t x = 0; x < w; ++x)
        if (wa[0][k][y][x][0] > 0 && std::isfinite(residual(y, x))) measured.push_back(residual(y, x));
    double scale = floor;
    if (!measured.empty()) {
      // torch's median of an even count is the lower of the two middle values.
      std::sort(measured.begin(), measured.end());
      scale = std::max(floor, 2.385 / 1.1774 * measured[(measured.size() - 1) / 2]);
    }
    for (int64_t y = 0; y < h; ++y) {
      for (int64_t x = 0; x < w; ++x) {
        const double r = residual(y, x);
        const double factor = std::isfinite(r) ? 1.0 / (1.0 + (r / scale) * (r / scale)) : 1.0;
        for (int c = 0; c < 2; ++c) {
          EXPECT_NEAR(ra[0][k][y][x][c], wa[0][k][y][x][c] * factor, 1e-6) << k << " " << y << " " << x;
        }
      }
    }
  }
  // The outlier, 40 px off where the edge's scale is about 2 px: (40/2)² ≈ 400, under 1 % of its weight left.
  EXPECT_LT(result[0][1][1][1][0].item<float>(), 0.01 * weight[0][1][1][1][0].item<float>());
  EXPECT_EQ(result[0][1][2][3][0].item<float>(), weight[0][1][2][3][0].item<float>());
  EXPECT_TRUE(at::equal(result[0][2], weight[0][2]));

  EXPECT_THROW(cauchy_reweighted(weight, target, coords, 0.0), Error);
  EXPECT_THROW(cauchy_reweighted(weight, target.narrow(1, 0, 2), coords, floor), Error);
}

// The CPU's one pass per edge (cauchy_reweighted_at_map) against the composite it replaces, geom::project_edges then
// cauchy_reweighted, on a perturbed map with outliers, unconfident pixels, points behind camera j, and a batch of 2.
TEST(CauchyReweighting, TheCpuPassMatchesTheProjectionComposite) {
  ba::testing::SceneOptions o;
  o.frames = 5;
  o.h = 12;
  o.w = 16;
  o.seed = 6;
  o.graph = ba::testing::GraphKind::kRandom;
  o.dtype = at::kFloat;
  const ba::testing::Scene s = ba::testing::make_scene(o);
  auto [poses, disps] = ba::testing::perturb(s, 1, 8, 0.03, 0.03, 0.1, 0.3);
  at::manual_seed(5);
  const int64_t e = s.ii.size(0);
  at::Tensor target = s.target + at::randn(s.target.sizes(), s.target.options()) * 0.3;
  target.masked_fill_((at::rand({1, e, o.h, o.w, 1}) < 0.05).expand_as(target), 25.0);  // outliers
  at::Tensor weight = s.weight.clone();
  weight.masked_fill_((at::rand({1, e, o.h, o.w, 1}) < 0.3).expand_as(weight), 0.0);
  weight[0][1].zero_();  // an edge without a confident pixel
  const auto batch = [](const at::Tensor& t) { return at::cat({t, t}, 0); };
  // The second batch: the truth with camera 3 turned half around (q = (0, 1, 0, 0)): the points of its edges are
  // behind the other camera, no projection.
  at::Tensor turned = s.poses.clone();
  turned[0][3].narrow(0, 3, 4).copy_(at::tensor({0.0f, 1.0f, 0.0f, 0.0f}));
  const at::Tensor poses2 = at::cat({poses, turned}, 0), disps2 = at::cat({disps, s.disps}, 0);
  const at::Tensor intrinsics2 = batch(s.intrinsics), target2 = batch(target), weight2 = batch(weight);

  const at::Tensor direct = cauchy_reweighted_at_map(weight2, target2, poses2, disps2, intrinsics2, s.ii, s.jj, 0.25);
  const geom::EdgeProjection at_map = geom::project_edges(poses2, disps2, intrinsics2, s.ii, s.jj, false);
  const at::Tensor coords = at::where(at_map.in_front.unsqueeze(-1), at_map.coords,
                                      at::full({}, std::numeric_limits<float>::quiet_NaN(), at_map.coords.options()));
  const at::Tensor composite = cauchy_reweighted(weight2, target2, coords, 0.25);
  ASSERT_EQ(direct.sizes(), composite.sizes());
  ASSERT_GT((~at_map.in_front).sum().item<int64_t>(), 0);
  ASSERT_LT((composite - weight2).abs().max().item<double>(), 1.0) << "some weights change";
  // float32 against float64 arithmetic: weights in [0, 1] agree to ~1e-6.
  EXPECT_LT((direct - composite).abs().max().item<double>(), 1e-5);
  EXPECT_TRUE(at::equal(direct[0][1], weight2[0][1]));
  // Other dtypes take the composite itself.
  const at::Tensor in_double =
      cauchy_reweighted_at_map(weight2.to(at::kDouble), target2.to(at::kDouble), poses2.to(at::kDouble),
                               disps2.to(at::kDouble), intrinsics2.to(at::kDouble), s.ii, s.jj, 0.25);
  EXPECT_LT((in_double - composite.to(at::kDouble)).abs().max().item<double>(), 1e-5);
  EXPECT_THROW(cauchy_reweighted_at_map(weight2, target2, poses2, disps2, intrinsics2, s.ii, s.jj, 0.0), Error);
  EXPECT_THROW(cauchy_reweighted_at_map(weight2.narrow(1, 0, 2), target2.narrow(1, 0, 2), poses2, disps2, intrinsics2,
                                        s.ii, s.jj, 0.25),
               Error);
}

// Why a source with fixed targets reweighs: a quarter of every edge's targets one pattern period (1.5 grid px) off,
// a consistent error no check of the flow rejects. Plain Gauss–Newton settles on a compromise between the true and
// the shifted correspondences; with the weights renewed between BA calls (as each update iteration does) the
// shifted ones lose their weight and the poses return to the truth.
TEST(CauchyReweighting, BaRecoversThePosesFromTargetsWithAShiftedQuarter) {
  ba::testing::SceneOptions o;
  o.frames = 5;
  o.h = 16;
  o.w = 24;
  o.seed = 4;
  const ba::testing::Scene s = ba::testing::make_scene(o);
  at::manual_seed(9);
  const at::Tensor shifted = (at::rand({1, s.ii.size(0), o.h, o.w, 1}, s.target.options()) < 0.25).expand_as(s.target);
  const at::Tensor offset = at::tensor({0.0, 1.5}, s.target.options());  // across the epipolar lines (motion along x)
  const at::Tensor target = at::where(shifted, s.target + offset, s.target);
  const auto [poses0, disps0] = ba::testing::perturb(s, 2, 21, 0.02, 0.02, 0.1, 0.2);

  ba::BaOptions options;
  options.ep = 1e-2;
  options.use_geometry = false;
  options.fixed_poses = 2;
  options.implementation = ba::Implementation::kFused;
  at::NoGradGuard no_grad;
  auto run = [&](bool reweight) {
    ba::BaProblem p;
    p.poses = poses0;
    p.disps = disps0;
    p.intrinsics = s.intrinsics;
    p.ii = s.ii;
    p.jj = s.jj;
    p.target = target;
    p.eta = at::full(disps0.sizes(), 1e-3, disps0.options());
    for (int call = 0; call < 12; ++call) {
      p.weight = s.weight;
      if (reweight) {
        const geom::EdgeProjection at_map = geom::project_edges(p.poses, p.disps, p.intrinsics, p.ii, p.jj, false);
        p.weight = cauchy_reweighted(s.weight, target, at_map.coords, 0.25);
      }
      const ba::BaResult result = ba::bundle_adjust(p, options);
      p.poses = result.poses;
      p.disps = result.disps;
    }
    return ba::testing::pose_error(p.poses, s.poses);
  };
  const auto [t_plain, r_plain] = run(false);
  const auto [t_robust, r_robust] = run(true);
  EXPECT_GT(t_plain, 1e-3);  // the shifted quarter biases plain least squares
  EXPECT_LT(t_robust, 0.1 * t_plain) << "plain " << t_plain << ", robust " << t_robust;
  EXPECT_LT(r_robust, 0.1 * r_plain) << "plain " << r_plain << ", robust " << r_robust;
}

}  // namespace
}  // namespace fslam::slam
