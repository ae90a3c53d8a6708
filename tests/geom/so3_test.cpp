#include "fslam/geom/so3.h"

#include <gtest/gtest.h>

#include "fslam/util/check.h"
#include "lie_test_utils.h"
#include "test_support.h"

namespace fslam::geom {
namespace {

using fslam::testing::relative_error;

TEST(So3, ExpLogRoundTripOverAllRegimes) {
  const at::Tensor phi = testing::rotation_vectors(testing::edge_case_angles(), 1);
  const at::Tensor back = so3::log(so3::exp(phi));
  EXPECT_LT((back - phi).abs().max().item<double>(), 1e-12);
}

TEST(So3, ExpIsUnitAndMatchesMatrixExponential) {
  const at::Tensor phi = testing::rotation_vectors(testing::edge_case_angles(), 2);
  const at::Tensor q = so3::exp(phi);
  EXPECT_LT((q.norm(2, -1) - 1).abs().max().item<double>(), 1e-14);
  const at::Tensor expected = at::linalg_matrix_exp(so3::hat(phi));
  EXPECT_LT((so3::matrix(q) - expected).abs().max().item<double>(), 1e-12);
}

TEST(So3, LogHandlesBothQuaternionSignsAndAnglesNearPi) {
  const at::Tensor phi = testing::rotation_vectors({M_PI - 1e-7, 2.5, 0.3}, 3);
  const at::Tensor q = so3::exp(phi);
  EXPECT_LT((so3::log(-q) - phi).abs().max().item<double>(), 1e-9);
}

TEST(So3, RotateMatchesMatrixProduct) {
  const at::Tensor q = so3::exp(testing::rotation_vectors({0.0, 0.3, 1.7, 3.1}, 4));
  const at::Tensor p = at::randn({4, 3}, at::kDouble);
  const at::Tensor expected = at::matmul(so3::matrix(q), p.unsqueeze(-1)).squeeze(-1);
  EXPECT_LT((so3::rotate(q, p) - expected).abs().max().item<double>(), 1e-14);
}

// rotate has two forms: the quaternion formula per point, and the matrix of a quaternion shared by many points.
// Both against R(q)·p, with their gradients: with respect to p exactly, with respect to q along the unit sphere
// (the two forms extend R(q) differently off it).
TEST(So3, RotateOfPointsSharingAQuaternionMatchesThePerPointForm) {
  const at::Tensor q = so3::exp(testing::rotation_vectors({0.0, 0.3, 1.7, 3.1}, 5)).view({4, 1, 4});
  const at::Tensor p = at::randn({4, 6, 3}, at::kDouble);
  const at::Tensor expected = at::matmul(so3::matrix(q), p.unsqueeze(-1)).squeeze(-1);
  const at::Tensor q_shared = q.clone().requires_grad_(true), p_shared = p.clone().requires_grad_(true);
  const at::Tensor q_each = q.expand({4, 6, 4}).contiguous().requires_grad_(true);
  const at::Tensor p_each = p.clone().requires_grad_(true);
  const at::Tensor shared = so3::rotate(q_shared, p_shared);  // 6 points per quaternion: the matrix form
  const at::Tensor each = so3::rotate(q_each, p_each);        // one point per quaternion: the quaternion formula
  EXPECT_LT((shared - expected).abs().max().item<double>(), 1e-14);
  EXPECT_LT((each - expected).abs().max().item<double>(), 1e-14);
  const at::Tensor upstream = at::randn({4, 6, 3}, at::kDouble);
  (shared * upstream).sum().backward();
  (each * upstream).sum().backward();
  EXPECT_LT((p_shared.grad() - p_each.grad()).abs().max().item<double>(), 1e-13);
  const at::Tensor grad_each = q_each.grad().sum(1, true);
  const auto tangent = [&](const at::Tensor& g) { return g - (g * q).sum(-1, true) * q; };
  EXPECT_LT((tangent(q_shared.grad()) - tangent(grad_each)).abs().max().item<double>(), 1e-12);
}

TEST(So3, FromMatrixInvertsMatrixForEveryShepperdBranch) {
  // Rotations by ~π about each axis select the x, y and z branches; small angles select the w branch.
  const at::Tensor phi =
      at::tensor({0.0, 0.0, 0.0, 3.1, 0.0, 0.0, 0.0, 3.1, 0.0, 0.0, 0.0, 3.1, 0.2, -0.4, 0.1}, at::kDouble)
          .view({5, 3});
  const at::Tensor q = so3::exp(phi);
  const at::Tensor back = so3::from_matrix(so3::matrix(q));
  // q and −q are one rotation: compare up to sign.
  const at::Tensor diff = at::minimum((back - q).abs().amax(-1), (back + q).abs().amax(-1));
  EXPECT_LT(diff.max().item<double>(), 1e-12);
}

TEST(So3, HatIsCrossProduct) {
  const at::Tensor a = at::randn({6, 3}, at::kDouble), b = at::randn({6, 3}, at::kDouble);
  const at::Tensor expected = at::linalg_cross(a, b, -1);
  EXPECT_LT(relative_error(at::matmul(so3::hat(a), b.unsqueeze(-1)).squeeze(-1), expected), 1e-14);
}

TEST(So3, RejectsWrongShapes) {
  EXPECT_THROW(so3::exp(at::zeros({2, 4}, at::kDouble)), fslam::Error);
  EXPECT_THROW(so3::log(at::zeros({2, 3}, at::kDouble)), fslam::Error);
  EXPECT_THROW(so3::exp(at::zeros({2, 3}, at::kLong)), fslam::Error);
}

}  // namespace
}  // namespace fslam::geom
