#include "fslam/eval/map_metrics.h"

#include <algorithm>
#include <cmath>

#include "fslam/eval/kd_tree.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

void check_cloud(const std::vector<Eigen::Vector3d>& cloud, const char* name) {
  FSLAM_CHECK(!cloud.empty(), "map metrics: the ", name, " point cloud is empty");
  for (const auto& p : cloud) FSLAM_CHECK(p.allFinite(), "map metrics: the ", name, " cloud has a non-finite point");
}

std::vector<Eigen::Vector3d> transformed(const std::vector<Eigen::Vector3d>& cloud, const Similarity3& s) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(cloud.size());
  for (const auto& p : cloud) out.push_back(s.apply(p));
  return out;
}

// Composition a ∘ b: x ↦ a(b(x)).
Similarity3 compose(const Similarity3& a, const Similarity3& b) {
  Similarity3 c;
  c.scale = a.scale * b.scale;
  c.rotation = a.rotation * b.rotation;
  c.translation = a.scale * (a.rotation * b.translation) + a.translation;
  return c;
}

void clipped_mean_rms(const std::vector<double>& d, double clip, double& mean, double& rms) {
  double sum = 0, sum2 = 0;
  for (double v : d) {
    const double c = std::min(v, clip);
    sum += c;
    sum2 += c * c;
  }
  mean = sum / static_cast<double>(d.size());
  rms = std::sqrt(sum2 / static_cast<double>(d.size()));
}

}  // namespace

void MapMetricsOptions::check() const {
  FSLAM_CHECK(max_distance > 0, "map metrics: max_distance must be > 0, got ", max_distance);
  FSLAM_CHECK(icp_iterations >= 0, "map metrics: icp_iterations must be >= 0, got ", icp_iterations);
  FSLAM_CHECK(icp_max_pair_distance > 0, "map metrics: icp_max_pair_distance must be > 0");
}

std::vector<double> nearest_distances(const std::vector<Eigen::Vector3d>& queries,
                                      const std::vector<Eigen::Vector3d>& cloud) {
  FSLAM_CHECK(!cloud.empty(), "nearest_distances: empty cloud");
  const KdTree3 tree(cloud);
  std::vector<double> out(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) {
    std::size_t index = 0;
    double d2 = 0;
    tree.nearest(queries[i], index, d2);
    out[i] = std::sqrt(d2);
  }
  return out;
}

MapMetrics compute_map_metrics(const std::vector<Eigen::Vector3d>& estimate,
                               const std::vector<Eigen::Vector3d>& ground_truth, const Similarity3& est_to_gt,
                               const MapMetricsOptions& options) {
  options.check();
  check_cloud(estimate, "estimated");
  check_cloud(ground_truth, "ground-truth");
  const KdTree3 gt_tree(ground_truth);
  MapMetrics m;
  m.transform = est_to_gt;
  std::vector<Eigen::Vector3d> est = transformed(estimate, est_to_gt);
  // Point-to-point ICP (rigid, Umeyama on the pairs within icp_max_pair_distance).
  for (int it = 0; it < options.icp_iterations; ++it) {
    Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(est.size())), dst(3, static_cast<Eigen::Index>(est.size()));
    Eigen::Index n = 0;
    for (const auto& p : est) {
      std::size_t index = 0;
      double d2 = 0;
      gt_tree.nearest(p, index, d2);
      if (d2 > options.icp_max_pair_distance * options.icp_max_pair_distance) continue;
      src.col(n) = p;
      dst.col(n) = ground_truth[index];
      ++n;
    }
    if (n < 3) break;
    const Similarity3 step = umeyama_alignment(src.leftCols(n), dst.leftCols(n), false);
    est = transformed(est, step);
    m.transform = compose(step, m.transform);
    if ((step.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-10 && step.translation.norm() < 1e-10) break;
  }
  std::vector<double> d_est(est.size());
  for (std::size_t i = 0; i < est.size(); ++i) {
    std::size_t index = 0;
    double d2 = 0;
    gt_tree.nearest(est[i], index, d2);
    d_est[i] = std::sqrt(d2);
  }
  const std::vector<double> d_gt = nearest_distances(ground_truth, est);
  clipped_mean_rms(d_est, options.max_distance, m.accuracy, m.accuracy_rmse);
  clipped_mean_rms(d_gt, options.max_distance, m.completion, m.completion_rmse);
  m.chamfer = 0.5 * (m.accuracy + m.completion);
  m.chamfer_rmse = 0.5 * (m.accuracy_rmse + m.completion_rmse);
  return m;
}

}  // namespace fslam::eval
