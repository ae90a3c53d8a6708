#include "fslam/eval/map_metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "fslam/eval/kd_tree.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

// A square grid of points in the plane z = height: n×n points, spacing h.
std::vector<Eigen::Vector3d> plane(int n, double h, double height, double x_offset = 0.0) {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) out.emplace_back(x_offset + i * h, j * h, height);
  return out;
}

TEST(KdTree, AgreesWithBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<Eigen::Vector3d> cloud;
  for (int i = 0; i < 2000; ++i) cloud.emplace_back(u(rng), u(rng), 0.1 * u(rng));
  for (int i = 0; i < 50; ++i) cloud.push_back(cloud[static_cast<std::size_t>(i)]);  // duplicates
  const KdTree3 tree(cloud);
  for (int q = 0; q < 500; ++q) {
    const Eigen::Vector3d query(1.5 * u(rng), 1.5 * u(rng), u(rng));
    double best = 1e300;
    for (const auto& p : cloud) best = std::min(best, (p - query).squaredNorm());
    std::size_t index = 0;
    double d2 = 0;
    ASSERT_TRUE(tree.nearest(query, index, d2));
    EXPECT_EQ(d2, best);
    EXPECT_EQ((cloud[index] - query).squaredNorm(), d2);
  }
  const KdTree3 empty({});
  std::size_t index = 0;
  double d2 = 0;
  EXPECT_FALSE(empty.nearest(Eigen::Vector3d::Zero(), index, d2));
}

TEST(MapMetrics, ParallelPlanesAtAKnownDistance) {
  // Same grid, 0.1 m apart: every nearest neighbour is straight across.
  const MapMetrics m = compute_map_metrics(plane(30, 0.2, 0.1), plane(30, 0.2, 0.0));
  EXPECT_NEAR(m.accuracy, 0.1, 1e-12);
  EXPECT_NEAR(m.completion, 0.1, 1e-12);
  EXPECT_NEAR(m.chamfer, 0.1, 1e-12);
  EXPECT_NEAR(m.accuracy_rmse, 0.1, 1e-12);
}

TEST(MapMetrics, DistancesAreClipped) {
  // 0.8 m apart: clipped to 0.5; with max_distance 1 the true 0.8.
  const MapMetrics clipped = compute_map_metrics(plane(10, 0.2, 0.8), plane(10, 0.2, 0.0));
  EXPECT_NEAR(clipped.accuracy, 0.5, 1e-12);
  EXPECT_NEAR(clipped.completion, 0.5, 1e-12);
  MapMetricsOptions wide;
  wide.max_distance = 1.0;
  EXPECT_NEAR(compute_map_metrics(plane(10, 0.2, 0.8), plane(10, 0.2, 0.0), {}, wide).accuracy, 0.8, 1e-12);
}

TEST(MapMetrics, PartialCoverageLowersCompletionOnly) {
  // Estimate covers the left half of the ground truth exactly: accuracy 0; completion: the right half's points
  // are 0.2·k m from the last covered column, k = 1..5, clipped at 0.5.
  const std::vector<Eigen::Vector3d> gt = plane(10, 0.2, 0.0);
  std::vector<Eigen::Vector3d> est;
  for (const auto& p : gt)
    if (p.x() < 0.9) est.push_back(p);
  const MapMetrics m = compute_map_metrics(est, gt);
  EXPECT_NEAR(m.accuracy, 0.0, 1e-12);
  const double expected = (0.2 + 0.4 + 0.5 + 0.5 + 0.5) / 10.0;
  EXPECT_NEAR(m.completion, expected, 1e-12);
  EXPECT_NEAR(m.chamfer, expected / 2, 1e-12);
}

TEST(MapMetrics, AppliesTheTrajectoryAlignmentAndIcp) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> gt;
  for (int i = 0; i < 3000; ++i) {  // three faces of a unit cube corner: constrains all 6 DoF for ICP
    const double a = u(rng), b = u(rng);
    gt.emplace_back(i % 3 == 0   ? Eigen::Vector3d(a, b, 0)
                    : i % 3 == 1 ? Eigen::Vector3d(a, 0, b)
                                 : Eigen::Vector3d(0, a, b));
  }
  Similarity3 s;  // est_to_gt
  s.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  s.translation = Eigen::Vector3d(0.5, -1.0, 2.0);
  s.scale = 1.5;
  std::vector<Eigen::Vector3d> est;
  for (const auto& g : gt) est.push_back(s.rotation.transpose() * (g - s.translation) / s.scale);
  const MapMetrics exact = compute_map_metrics(est, gt, s);
  EXPECT_NEAR(exact.accuracy, 0.0, 1e-12);
  EXPECT_NEAR(exact.completion, 0.0, 1e-12);
  // A slightly wrong alignment (2 cm, 1°) is recovered by ICP.
  Similarity3 off = s;
  off.translation += Eigen::Vector3d(0.02, -0.01, 0.015);
  off.rotation = Eigen::AngleAxisd(M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix() * s.rotation;
  const MapMetrics rough = compute_map_metrics(est, gt, off);
  EXPECT_GT(rough.accuracy, 0.005);
  MapMetricsOptions icp;
  icp.icp_iterations = 50;
  const MapMetrics refined = compute_map_metrics(est, gt, off, icp);
  EXPECT_LT(refined.accuracy, 1e-6);
  EXPECT_LT(refined.chamfer, 1e-6);
}

TEST(MapMetrics, BadInputsAreErrors) {
  EXPECT_THROW(compute_map_metrics({}, plane(3, 1, 0)), Error);
  EXPECT_THROW(compute_map_metrics(plane(3, 1, 0), {}), Error);
  MapMetricsOptions bad;
  bad.max_distance = 0;
  EXPECT_THROW(compute_map_metrics(plane(3, 1, 0), plane(3, 1, 0), {}, bad), Error);
}

}  // namespace
}  // namespace fslam::eval
