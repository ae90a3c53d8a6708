#include "fslam/geom/sim3.h"

#include <gtest/gtest.h>

#include "fslam/geom/se3.h"
#include "fslam/geom/so3.h"
#include "fslam/util/check.h"
#include "lie_test_utils.h"
#include "test_support.h"

namespace fslam::geom {
namespace {

using fslam::testing::autograd_jacobian;
using fslam::testing::numeric_jacobian;
using fslam::testing::relative_error;

// sim(3) tangents with the edge-case angles, random translations and log-scales including 0 and tiny values.
at::Tensor sim3_tangents(uint64_t seed) {
  const at::Tensor se3_part = testing::se3_tangents(seed);
  const int64_t n = se3_part.size(0);
  at::Tensor sigma = 0.5 * at::randn({n, 1}, at::kDouble);
  sigma[0] = 0.0;
  sigma[1] = 1e-9;
  sigma[2] = -1e-6;
  return at::cat({se3_part, sigma}, -1);
}

at::Tensor random_transforms(int64_t n, uint64_t seed) {
  at::manual_seed(seed);
  return sim3::exp(at::randn({n, 7}, at::kDouble));
}

at::Tensor generator(const at::Tensor& xi) {
  const at::Tensor eye = at::eye(3, at::kDouble);
  const at::Tensor block = so3::hat(xi.narrow(-1, 3, 3)) + xi.narrow(-1, 6, 1).unsqueeze(-1) * eye;
  const at::Tensor top = at::cat({block, xi.narrow(-1, 0, 3).unsqueeze(-1)}, -1);
  return at::cat({top, at::zeros_like(top.narrow(-2, 0, 1))}, -2);
}

TEST(Sim3, ExpMatchesMatrixExponential) {
  const at::Tensor xi = sim3_tangents(30);
  EXPECT_LT((sim3::matrix(sim3::exp(xi)) - at::linalg_matrix_exp(generator(xi))).abs().max().item<double>(), 1e-11);
}

TEST(Sim3, LogExpRoundTrip) {
  const at::Tensor xi = sim3_tangents(31);
  EXPECT_LT((sim3::log(sim3::exp(xi)) - xi).abs().max().item<double>(), 1e-9);
}

TEST(Sim3, ExpLogRoundTripOnRandomAndNearIdentity) {
  const at::Tensor s = at::cat(
      {random_transforms(10, 32), sim3::exp(1e-10 * at::randn({3, 7}, at::kDouble)), sim3::identity({1}, at::kDouble)});
  EXPECT_LT((sim3::matrix(sim3::exp(sim3::log(s))) - sim3::matrix(s)).abs().max().item<double>(), 1e-11);
}

TEST(Sim3, ReducesToSe3AtUnitScale) {
  const at::Tensor xi = testing::se3_tangents(33);
  const at::Tensor sim = sim3::exp(at::cat({xi, at::zeros({xi.size(0), 1}, at::kDouble)}, -1));
  EXPECT_LT((sim3::matrix(sim) - se3::matrix(se3::exp(xi))).abs().max().item<double>(), 1e-12);
  EXPECT_TRUE(at::equal(sim3::to_se3(sim3::from_se3(se3::exp(xi))), se3::exp(xi)));
}

TEST(Sim3, GroupAxiomsAndAction) {
  const at::Tensor a = random_transforms(6, 34), b = random_transforms(6, 35), c = random_transforms(6, 36);
  auto m = [](const at::Tensor& t) { return sim3::matrix(t); };
  EXPECT_LT((m(sim3::mul(sim3::mul(a, b), c)) - m(sim3::mul(a, sim3::mul(b, c)))).abs().max().item<double>(), 1e-10);
  EXPECT_LT((m(sim3::mul(a, b)) - at::matmul(m(a), m(b))).abs().max().item<double>(), 1e-11);
  EXPECT_LT((m(sim3::inv(a)) - at::linalg_inv(m(a))).abs().max().item<double>(), 1e-11);
  const at::Tensor ph = at::randn({6, 4}, at::kDouble);
  const at::Tensor expected = at::matmul(m(a), ph.unsqueeze(-1)).squeeze(-1);
  EXPECT_LT((sim3::act(a, ph) - expected).abs().max().item<double>(), 1e-12);
  const at::Tensor p = ph.narrow(-1, 0, 3);
  const at::Tensor expected3 =
      at::matmul(m(a), at::cat({p, at::ones({6, 1}, at::kDouble)}, -1).unsqueeze(-1)).squeeze(-1).narrow(-1, 0, 3);
  EXPECT_LT((sim3::act(a, p) - expected3).abs().max().item<double>(), 1e-12);
}

TEST(Sim3, AdjointIdentityAndTranspose) {
  const at::Tensor s = random_transforms(8, 37);
  const at::Tensor xi = 0.5 * at::randn({8, 7}, at::kDouble);
  const at::Tensor lhs = sim3::mul(sim3::mul(s, sim3::exp(xi)), sim3::inv(s));
  EXPECT_LT((sim3::matrix(lhs) - sim3::matrix(sim3::exp(sim3::adj(s, xi)))).abs().max().item<double>(), 1e-10);
  const at::Tensor adj = sim3::adj_matrix(s);
  EXPECT_LT((sim3::adj(s, xi) - at::matmul(adj, xi.unsqueeze(-1)).squeeze(-1)).abs().max().item<double>(), 1e-12);
  const at::Tensor a = at::randn({8, 7}, at::kDouble);
  const at::Tensor expected = at::matmul(adj.transpose(-1, -2), a.unsqueeze(-1)).squeeze(-1);
  EXPECT_LT((sim3::adjT(s, a) - expected).abs().max().item<double>(), 1e-12);
}

TEST(Sim3, MatrixRoundTripAndRetraction) {
  const at::Tensor s = random_transforms(5, 38);
  EXPECT_LT((sim3::matrix(sim3::from_matrix(sim3::matrix(s))) - sim3::matrix(s)).abs().max().item<double>(), 1e-12);
  const at::Tensor xi = 0.1 * at::randn({5, 7}, at::kDouble);
  const at::Tensor expected = at::matmul(sim3::matrix(sim3::exp(xi)), sim3::matrix(s));
  EXPECT_LT((sim3::matrix(sim3::retr(s, xi)) - expected).abs().max().item<double>(), 1e-12);
}

TEST(Sim3, AutogradOfExpLogActMatchesFiniteDifferences) {
  const at::Tensor xi = 0.7 * at::randn({1, 7}, at::kDouble);
  auto f_exp = [](const at::Tensor& x) { return sim3::matrix(sim3::exp(x)); };
  EXPECT_LT(relative_error(autograd_jacobian(f_exp, xi), numeric_jacobian(f_exp, xi)), 1e-7);
  const at::Tensor base = sim3::exp(xi);
  auto f_log = [&](const at::Tensor& delta) { return sim3::log(sim3::retr(base, delta)); };
  const at::Tensor zero = at::zeros({1, 7}, at::kDouble);
  EXPECT_LT(relative_error(autograd_jacobian(f_log, zero), numeric_jacobian(f_log, zero)), 1e-7);
  const at::Tensor points = at::randn({1, 3}, at::kDouble);
  auto f_act = [&](const at::Tensor& s) { return sim3::act(s, points); };
  EXPECT_LT(relative_error(autograd_jacobian(f_act, base), numeric_jacobian(f_act, base)), 1e-7);
}

TEST(Sim3, RejectsBadInput) {
  EXPECT_THROW(sim3::exp(at::zeros({2, 6}, at::kDouble)), fslam::Error);
  at::Tensor mirror = at::eye(4, at::kDouble);
  mirror[0][0] = -1.0;
  EXPECT_THROW(sim3::from_matrix(mirror), fslam::Error);
}

}  // namespace
}  // namespace fslam::geom
