#include "fslam/geom/se3.h"

#include <gtest/gtest.h>

#include "fslam/geom/so3.h"
#include "fslam/util/check.h"
#include "lie_test_utils.h"
#include "test_support.h"

namespace fslam::geom {
namespace {

using fslam::testing::autograd_jacobian;
using fslam::testing::numeric_jacobian;
using fslam::testing::relative_error;

// Generic poses: random rotations (all angles) and translations, [n, 7] float64.
at::Tensor random_poses(int64_t n, uint64_t seed) {
  at::manual_seed(seed);
  return se3::exp(at::randn({n, 6}, at::kDouble));
}

// The 4×4 generator of ξ = (τ, φ): [[hat(φ), τ], [0, 0]].
at::Tensor generator(const at::Tensor& xi) {
  const at::Tensor top = at::cat({so3::hat(xi.narrow(-1, 3, 3)), xi.narrow(-1, 0, 3).unsqueeze(-1)}, -1);
  return at::cat({top, at::zeros_like(top.narrow(-2, 0, 1))}, -2);
}

TEST(Se3, ExpMatchesMatrixExponentialOfGenerator) {
  const at::Tensor xi = testing::se3_tangents(10);
  EXPECT_LT((se3::matrix(se3::exp(xi)) - at::linalg_matrix_exp(generator(xi))).abs().max().item<double>(), 1e-12);
}

TEST(Se3, LogExpRoundTripIncludingSmallAnglesAndNearPi) {
  const at::Tensor xi = testing::se3_tangents(11);
  const at::Tensor back = se3::log(se3::exp(xi));
  // Near θ = π the translation part's V⁻¹ is well conditioned, so the tolerance stays tight.
  EXPECT_LT((back - xi).abs().max().item<double>(), 1e-9);
  const at::Tensor generic = xi.narrow(0, 0, 12);  // angles ≤ 3
  EXPECT_LT((se3::log(se3::exp(generic)) - generic).abs().max().item<double>(), 1e-12);
}

TEST(Se3, ExpLogRoundTripOnRandomAndNearIdentityPoses) {
  const at::Tensor poses =
      at::cat({random_poses(20, 12), se3::exp(1e-9 * at::randn({5, 6}, at::kDouble)), se3::identity({2}, at::kDouble)});
  const at::Tensor back = se3::exp(se3::log(poses));
  EXPECT_LT((se3::matrix(back) - se3::matrix(poses)).abs().max().item<double>(), 1e-12);
}

TEST(Se3, GroupAxioms) {
  const at::Tensor a = random_poses(8, 13), b = random_poses(8, 14), c = random_poses(8, 15);
  const at::Tensor e = se3::identity({8}, at::kDouble);
  auto m = [](const at::Tensor& t) { return se3::matrix(t); };
  EXPECT_LT((m(se3::mul(se3::mul(a, b), c)) - m(se3::mul(a, se3::mul(b, c)))).abs().max().item<double>(), 1e-12);
  EXPECT_LT((m(se3::mul(a, e)) - m(a)).abs().max().item<double>(), 1e-14);
  EXPECT_LT((m(se3::mul(a, se3::inv(a))) - m(e)).abs().max().item<double>(), 1e-12);
  EXPECT_LT((m(se3::mul(a, b)) - at::matmul(m(a), m(b))).abs().max().item<double>(), 1e-12);
  EXPECT_LT((m(se3::inv(a)) - at::linalg_inv(m(a))).abs().max().item<double>(), 1e-12);
}

TEST(Se3, ActMatchesMatrixMultiplyFor3And4Vectors) {
  const at::Tensor poses = random_poses(6, 16);
  const at::Tensor p = at::randn({6, 3}, at::kDouble);
  const at::Tensor ph = at::cat({p, at::rand({6, 1}, at::kDouble)}, -1);
  const at::Tensor expected = at::matmul(se3::matrix(poses), ph.unsqueeze(-1)).squeeze(-1);
  EXPECT_LT((se3::act(poses, ph) - expected).abs().max().item<double>(), 1e-13);
  const at::Tensor expected3 =
      at::matmul(se3::matrix(poses), at::cat({p, at::ones({6, 1}, at::kDouble)}, -1).unsqueeze(-1))
          .squeeze(-1)
          .narrow(-1, 0, 3);
  EXPECT_LT((se3::act(poses, p) - expected3).abs().max().item<double>(), 1e-13);
}

TEST(Se3, BatchDimensionsBroadcast) {
  const at::Tensor a = random_poses(3, 17).view({3, 1, 7});
  const at::Tensor b = random_poses(4, 18).view({1, 4, 7});
  const at::Tensor ab = se3::mul(a, b);
  ASSERT_EQ(ab.sizes(), (at::IntArrayRef{3, 4, 7}));
  const at::Tensor expected = at::matmul(se3::matrix(a), se3::matrix(b));
  EXPECT_LT((se3::matrix(ab) - expected).abs().max().item<double>(), 1e-12);
  const at::Tensor points = at::randn({5, 1, 1, 3}, at::kDouble);
  EXPECT_EQ(se3::act(a, points).sizes(), (at::IntArrayRef{5, 3, 1, 3}));
}

TEST(Se3, AdjointIdentity) {
  const at::Tensor poses = random_poses(10, 19);
  const at::Tensor xi = testing::se3_tangents(20).narrow(0, 0, 10);
  const at::Tensor lhs = se3::mul(se3::mul(poses, se3::exp(xi)), se3::inv(poses));
  const at::Tensor rhs = se3::exp(se3::adj(poses, xi));
  EXPECT_LT((se3::matrix(lhs) - se3::matrix(rhs)).abs().max().item<double>(), 1e-11);
  const at::Tensor via_matrix = at::matmul(se3::adj_matrix(poses), xi.unsqueeze(-1)).squeeze(-1);
  EXPECT_LT((se3::adj(poses, xi) - via_matrix).abs().max().item<double>(), 1e-12);
}

TEST(Se3, AdjointTransposeMatchesMatrix) {
  const at::Tensor poses = random_poses(7, 21);
  const at::Tensor a = at::randn({7, 6}, at::kDouble);
  const at::Tensor expected = at::matmul(se3::adj_matrix(poses).transpose(-1, -2), a.unsqueeze(-1)).squeeze(-1);
  EXPECT_LT((se3::adjT(poses, a) - expected).abs().max().item<double>(), 1e-12);
}

TEST(Se3, RetractionIsLeftMultiplication) {
  const at::Tensor poses = random_poses(4, 22);
  const at::Tensor xi = 0.1 * at::randn({4, 6}, at::kDouble);
  const at::Tensor expected = at::matmul(se3::matrix(se3::exp(xi)), se3::matrix(poses));
  EXPECT_LT((se3::matrix(se3::retr(poses, xi)) - expected).abs().max().item<double>(), 1e-12);
}

TEST(Se3, MatrixRoundTrip) {
  const at::Tensor poses = random_poses(9, 23);
  const at::Tensor back = se3::from_matrix(se3::matrix(poses));
  EXPECT_LT((se3::matrix(back) - se3::matrix(poses)).abs().max().item<double>(), 1e-13);
}

// Autograd through the composites against central differences, at generic, tiny and zero rotation angles.
TEST(Se3, AutogradOfExpMatchesFiniteDifferences) {
  for (const double angle : {0.0, 1e-4, 0.05, 0.7, 2.9}) {
    at::Tensor xi = testing::se3_tangents(24).narrow(0, 0, 1).clone();
    xi.narrow(-1, 3, 3).copy_(testing::rotation_vectors({angle}, 25));
    auto f = [](const at::Tensor& x) { return se3::matrix(se3::exp(x)); };
    EXPECT_LT(relative_error(autograd_jacobian(f, xi), numeric_jacobian(f, xi)), 1e-7) << "angle " << angle;
  }
}

TEST(Se3, AutogradOfLogMatchesFiniteDifferences) {
  for (const double angle : {1e-4, 0.05, 0.7, 2.9}) {
    at::Tensor xi = at::zeros({1, 6}, at::kDouble);
    xi.narrow(-1, 0, 3).copy_(at::randn({1, 3}, at::kDouble));
    xi.narrow(-1, 3, 3).copy_(testing::rotation_vectors({angle}, 26));
    // Differentiate log through a tangent parametrisation so that the quaternion stays on the unit sphere.
    const at::Tensor base = se3::exp(xi);
    auto f = [&](const at::Tensor& delta) { return se3::log(se3::retr(base, delta)); };
    const at::Tensor zero = at::zeros({1, 6}, at::kDouble);
    EXPECT_LT(relative_error(autograd_jacobian(f, zero), numeric_jacobian(f, zero)), 1e-7) << "angle " << angle;
  }
}

TEST(Se3, AutogradOfActMatchesFiniteDifferences) {
  const at::Tensor pose = random_poses(1, 27);
  const at::Tensor points = at::randn({1, 4}, at::kDouble);
  auto f_pose = [&](const at::Tensor& p) { return se3::act(p, points); };
  EXPECT_LT(relative_error(autograd_jacobian(f_pose, pose), numeric_jacobian(f_pose, pose)), 1e-7);
  auto f_points = [&](const at::Tensor& x) { return se3::act(pose, x); };
  EXPECT_LT(relative_error(autograd_jacobian(f_points, points), numeric_jacobian(f_points, points)), 1e-7);
}

TEST(Se3, GradientIsFiniteAtExactIdentity) {
  const at::Tensor xi = at::zeros({1, 6}, at::kDouble).set_requires_grad(true);
  se3::log(se3::exp(xi)).sum().backward();
  EXPECT_TRUE(at::isfinite(xi.grad()).all().item<bool>());
  EXPECT_LT((xi.grad() - 1).abs().max().item<double>(), 1e-12);
}

TEST(Se3, RejectsWrongShapes) {
  EXPECT_THROW(se3::exp(at::zeros({3, 7}, at::kDouble)), fslam::Error);
  EXPECT_THROW(se3::log(at::zeros({3, 6}, at::kDouble)), fslam::Error);
  EXPECT_THROW(se3::act(se3::identity({1}, at::kDouble), at::zeros({1, 5}, at::kDouble)), fslam::Error);
}

}  // namespace
}  // namespace fslam::geom
