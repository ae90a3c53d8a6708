#include "fslam/geom/projective.h"

#include <gtest/gtest.h>

#include "fslam/geom/se3.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::geom {
namespace {

using fslam::testing::numeric_jacobian;
using fslam::testing::relative_error;

// A small scene: N frames looking roughly along +z, inverse depths in [0.2, 1.2], intrinsics of a 16×12 grid.
struct Scene {
  at::Tensor poses, disps, intrinsics, ii, jj;
};

Scene make_scene(uint64_t seed, int64_t n = 3, int64_t h = 6, int64_t w = 8) {
  at::manual_seed(seed);
  Scene s;
  at::Tensor xi = at::zeros({1, n, 6}, at::kDouble);
  xi.narrow(-1, 0, 3).normal_(0.0, 0.2);
  xi.narrow(-1, 3, 3).normal_(0.0, 0.05);
  s.poses = se3::exp(xi);
  s.disps = 0.2 + at::rand({1, n, h, w}, at::kDouble);
  s.intrinsics = at::tensor({7.0, 6.5, 3.6, 2.4}, at::kDouble).repeat({1, n, 1});
  s.ii = at::tensor({0, 1, 2, 0}, at::kLong);
  s.jj = at::tensor({1, 0, 0, 2}, at::kLong);
  return s;
}

TEST(Projective, ProjectionInvertsBackProjection) {
  const Scene s = make_scene(1);
  const at::Tensor points = iproj(s.disps, s.intrinsics);
  const at::Tensor pixels = proj(points, s.intrinsics.unsqueeze(-2).unsqueeze(-2));
  const at::Tensor grid = pixel_grid(6, 8, at::TensorOptions().dtype(at::kDouble));
  EXPECT_LT((pixels - grid).abs().max().item<double>(), 1e-12);
}

// The reference: every pixel transformed with 4×4 matrices, in plain loops.
TEST(Projective, InducedFlowMatchesPerPixelReference) {
  const Scene s = make_scene(2);
  const InducedFlow induced = induced_flow(s.poses, s.disps, s.intrinsics, s.ii, s.jj);
  const at::Tensor mats = se3::matrix(s.poses)[0];
  const auto k = s.intrinsics[0][0];
  const double fx = k[0].item<double>(), fy = k[1].item<double>(), cx = k[2].item<double>(), cy = k[3].item<double>();
  for (int64_t e = 0; e < s.ii.size(0); ++e) {
    const int64_t i = s.ii[e].item<int64_t>(), j = s.jj[e].item<int64_t>();
    const at::Tensor t_ji = at::matmul(mats[j], at::linalg_inv(mats[i]));
    for (int64_t y = 0; y < 6; ++y) {
      for (int64_t x = 0; x < 8; ++x) {
        const double d = s.disps[0][i][y][x].item<double>();
        const at::Tensor world = at::tensor({(x - cx) / fx / d, (y - cy) / fy / d, 1.0 / d, 1.0}, at::kDouble);
        const at::Tensor cam = at::matmul(t_ji, world);
        const double u = fx * cam[0].item<double>() / cam[2].item<double>() + cx;
        const double v = fy * cam[1].item<double>() / cam[2].item<double>() + cy;
        EXPECT_NEAR(induced.flow[0][e][y][x][0].item<double>(), u - x, 1e-10);
        EXPECT_NEAR(induced.flow[0][e][y][x][1].item<double>(), v - y, 1e-10);
        const bool in_front = cam[2].item<double>() * d > kMinDepth;
        const bool inside = u >= 0 && u <= 7 && v >= 0 && v <= 5;
        EXPECT_EQ(induced.valid[0][e][y][x].item<bool>(), in_front && inside);
      }
    }
  }
}

// Perturbations applied as the Jacobians define them: T_k ← Exp(δ)·T_k, d_i ← d_i + δ.
TEST(Projective, JacobiansMatchCentralDifferences) {
  const Scene s = make_scene(3);
  const EdgeProjection projection = project_edges(s.poses, s.disps, s.intrinsics, s.ii, s.jj, true);
  for (int64_t e = 0; e < s.ii.size(0); ++e) {
    const int64_t i = s.ii[e].item<int64_t>(), j = s.jj[e].item<int64_t>();
    const at::Tensor ii = s.ii.narrow(0, e, 1), jj = s.jj.narrow(0, e, 1);
    auto coords_with_pose = [&](int64_t frame) {
      return [&, frame](const at::Tensor& delta) {
        at::Tensor poses = s.poses.clone();
        poses[0][frame] = se3::retr(s.poses[0][frame], delta);
        return project_edges(poses, s.disps, s.intrinsics, ii, jj, false).coords;
      };
    };
    const at::Tensor zero = at::zeros({6}, at::kDouble);
    // [h·w·2, 6] → [h, w, 2, 6]
    const at::Tensor numeric_j = numeric_jacobian(coords_with_pose(j), zero).view({6, 8, 2, 6});
    const at::Tensor numeric_i = numeric_jacobian(coords_with_pose(i), zero).view({6, 8, 2, 6});
    EXPECT_LT(relative_error(projection.jac_pose_j[0][e], numeric_j), 1e-6) << "edge " << e;
    EXPECT_LT(relative_error(projection.jac_pose_i[0][e], numeric_i), 1e-6) << "edge " << e;
    // ∂u_j/∂d_i is per pixel: perturb all of frame i's inverse depths at once and read the diagonal.
    auto coords_with_disp = [&](const at::Tensor& delta) {
      at::Tensor disps = s.disps.clone();
      disps[0][i] += delta;
      return project_edges(s.poses, disps, s.intrinsics, ii, jj, false).coords;
    };
    const double step = 1e-6;
    const at::Tensor shift = at::full({6, 8}, step, at::kDouble);
    const at::Tensor numeric_d = (coords_with_disp(shift) - coords_with_disp(-shift))[0][0] / (2 * step);
    EXPECT_LT(relative_error(projection.jac_disp[0][e], numeric_d), 1e-6) << "edge " << e;
  }
}

TEST(Projective, PointsBehindTheCameraAreInvalid) {
  Scene s = make_scene(4, 2);
  s.ii = at::tensor({0}, at::kLong);
  s.jj = at::tensor({1}, at::kLong);
  // Frame 1 looks backwards (rotated by π about y): every point of frame 0 is behind it.
  at::Tensor xi = at::zeros({1, 2, 6}, at::kDouble);
  xi[0][1][4] = M_PI;
  s.poses = se3::exp(xi);
  const EdgeProjection projection = project_edges(s.poses, s.disps, s.intrinsics, s.ii, s.jj, true);
  EXPECT_FALSE(projection.in_front.any().item<bool>());
  EXPECT_FALSE(projection.valid.any().item<bool>());
  EXPECT_TRUE(at::isfinite(projection.coords).all().item<bool>());
  EXPECT_TRUE(at::isfinite(projection.jac_pose_i).all().item<bool>());
}

TEST(Projective, InverseDepthZeroIsAPointAtInfinity) {
  Scene s = make_scene(5, 2);
  s.ii = at::tensor({0}, at::kLong);
  s.jj = at::tensor({1}, at::kLong);
  s.disps.zero_();
  // A pure translation moves points at infinity by nothing.
  at::Tensor xi = at::zeros({1, 2, 6}, at::kDouble);
  xi[0][1][0] = 0.5;
  s.poses = se3::exp(xi);
  const InducedFlow induced = induced_flow(s.poses, s.disps, s.intrinsics, s.ii, s.jj);
  EXPECT_LT(induced.flow.abs().max().item<double>(), 1e-12);
}

TEST(Projective, AutogradReachesPosesAndDepths) {
  Scene s = make_scene(6);
  s.poses.set_requires_grad(true);
  s.disps.set_requires_grad(true);
  induced_flow(s.poses, s.disps, s.intrinsics, s.ii, s.jj).flow.sum().backward();
  EXPECT_GT(s.poses.grad().abs().sum().item<double>(), 0.0);
  EXPECT_GT(s.disps.grad().abs().sum().item<double>(), 0.0);
}

TEST(Projective, RejectsBadGraphsAndShapes) {
  const Scene s = make_scene(7);
  EXPECT_THROW(induced_flow(s.poses, s.disps, s.intrinsics, at::tensor({1}, at::kLong), at::tensor({1}, at::kLong)),
               fslam::Error);
  EXPECT_THROW(induced_flow(s.poses, s.disps, s.intrinsics, at::tensor({0}, at::kLong), at::tensor({5}, at::kLong)),
               fslam::Error);
  EXPECT_THROW(induced_flow(s.poses, s.disps.squeeze(0), s.intrinsics, s.ii, s.jj), fslam::Error);
  EXPECT_THROW(induced_flow(s.poses, s.disps, s.intrinsics, s.ii.to(at::kInt), s.jj), fslam::Error);
}

}  // namespace
}  // namespace fslam::geom
