#include "fslam/eval/umeyama.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

Eigen::Matrix3Xd random_points(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

Similarity3 random_similarity(std::mt19937& rng, double scale) {
  std::normal_distribution<double> g;
  Similarity3 s;
  s.rotation = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  s.translation = Eigen::Vector3d(g(rng), g(rng), g(rng)) * 5.0;
  s.scale = scale;
  return s;
}

Eigen::Matrix3Xd apply(const Similarity3& s, const Eigen::Matrix3Xd& p) {
  Eigen::Matrix3Xd out(3, p.cols());
  for (Eigen::Index i = 0; i < p.cols(); ++i) out.col(i) = s.apply(p.col(i));
  return out;
}

// Exact data: the fit is limited by float64 round-off only (~1e-15 relative); 1e-9 leaves a wide margin.
TEST(Umeyama, RecoversAKnownSimilarity) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Similarity3 truth = random_similarity(rng, 0.1 + 0.2 * trial);
    const Eigen::Matrix3Xd src = random_points(3 + trial * 5, rng);
    const Similarity3 fit = umeyama_alignment(src, apply(truth, src), true);
    EXPECT_NEAR((fit.rotation - truth.rotation).cwiseAbs().maxCoeff(), 0.0, 1e-9);
    EXPECT_NEAR((fit.translation - truth.translation).cwiseAbs().maxCoeff(), 0.0, 1e-9);
    EXPECT_NEAR(fit.scale, truth.scale, 1e-9);
    EXPECT_NEAR(fit.rotation.determinant(), 1.0, 1e-12);
  }
}

TEST(Umeyama, RigidFitKeepsUnitScale) {
  std::mt19937 rng(11);
  const Similarity3 truth = random_similarity(rng, 1.0);
  const Eigen::Matrix3Xd src = random_points(10, rng);
  const Similarity3 fit = umeyama_alignment(src, apply(truth, src), false);
  EXPECT_EQ(fit.scale, 1.0);
  EXPECT_NEAR((fit.rotation - truth.rotation).cwiseAbs().maxCoeff(), 0.0, 1e-9);
  EXPECT_NEAR((fit.translation - truth.translation).cwiseAbs().maxCoeff(), 0.0, 1e-9);
}

TEST(Umeyama, MirroredDataStillGivesAProperRotation) {
  std::mt19937 rng(3);
  const Eigen::Matrix3Xd src = random_points(12, rng);
  Eigen::Matrix3Xd dst = src;
  dst.row(2) *= -1.0;  // a reflection: the best proper rotation, not the mirror
  const Similarity3 fit = umeyama_alignment(src, dst, true);
  EXPECT_NEAR(fit.rotation.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(fit.rotation.allFinite());
}

TEST(Umeyama, PlanarPointsAreFine) {
  std::mt19937 rng(5);
  Eigen::Matrix3Xd src = random_points(8, rng);
  src.row(2).setZero();
  const Similarity3 truth = random_similarity(rng, 2.5);
  const Similarity3 fit = umeyama_alignment(src, apply(truth, src), true);
  EXPECT_NEAR((fit.rotation - truth.rotation).cwiseAbs().maxCoeff(), 0.0, 1e-9);
  EXPECT_NEAR(fit.scale, 2.5, 1e-9);
}

TEST(Umeyama, DegenerateInputsAreErrors) {
  std::mt19937 rng(1);
  const Eigen::Matrix3Xd two = random_points(2, rng);
  EXPECT_THROW(umeyama_alignment(two, two, true), Error);
  Eigen::Matrix3Xd line(3, 5);
  for (int i = 0; i < 5; ++i) line.col(i) = Eigen::Vector3d(1, 2, 3) + i * Eigen::Vector3d(0.3, -0.1, 0.7);
  try {
    umeyama_alignment(line, line, true);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
  const Eigen::Matrix3Xd same = Eigen::Matrix3Xd::Ones(3, 6);
  EXPECT_THROW(umeyama_alignment(same, same, false), Error);
  EXPECT_THROW(umeyama_alignment(random_points(4, rng), random_points(5, rng), true), Error);
}

TEST(Alignment, ScaleOnlyAndFirstN) {
  std::mt19937 rng(9);
  const Similarity3 truth = random_similarity(rng, 1.7);
  const Eigen::Matrix3Xd est = random_points(20, rng);
  Eigen::Matrix3Xd ref = apply(truth, est);
  const Similarity3 scale_only = fit_alignment(est, ref, Alignment::kScale);
  EXPECT_NEAR(scale_only.scale, 1.7, 1e-9);
  EXPECT_EQ(scale_only.rotation, Eigen::Matrix3d::Identity());
  EXPECT_EQ(scale_only.translation, Eigen::Vector3d::Zero());
  // Corrupt the last 10 reference points: aligning on the first 10 still recovers the truth.
  ref.rightCols(10) += Eigen::Matrix3Xd::Constant(3, 10, 4.0);
  const Similarity3 first = fit_alignment(est, ref, Alignment::kSim3, 10);
  EXPECT_NEAR(first.scale, 1.7, 1e-9);
  EXPECT_NEAR((first.translation - truth.translation).norm(), 0.0, 1e-9);
  const Similarity3 none = fit_alignment(est, ref, Alignment::kNone);
  EXPECT_EQ(none.scale, 1.0);
  EXPECT_THROW(fit_alignment(est, ref, Alignment::kSE3, 21), Error);
  EXPECT_THROW(parse_alignment("affine"), Error);
  EXPECT_EQ(parse_alignment("sim3"), Alignment::kSim3);
}

}  // namespace
}  // namespace fslam::eval
