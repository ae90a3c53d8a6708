// Dense-map quality against a ground-truth point cloud (the paper's accuracy / completion / Chamfer, Tables 3-4).
//
// The estimated cloud is first mapped into the ground-truth frame by the trajectory's alignment (x ↦ s·R·x + t,
// normally the Sim(3) of the ATE) and optionally refined by point-to-point ICP. With nearest-neighbour distances
// (k-d tree) clipped at `max_distance` (default 0.5 m):
//   accuracy   = mean over estimated points p of min(d(p, GT), max_distance)
//   completion = mean over ground-truth points g of min(d(g, EST), max_distance)
//   chamfer    = (accuracy + completion) / 2
// and the same three with root-mean-square instead of mean (the `_rmse` fields).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "fslam/eval/umeyama.h"

namespace fslam::eval {

struct MapMetricsOptions {
  double max_distance = 0.5;           // metres; distances are clipped here (> 0)
  int icp_iterations = 0;              // 0: no ICP refinement after the alignment
  double icp_max_pair_distance = 0.1;  // metres; ICP pairs farther apart are ignored
  void check() const;
};

struct MapMetrics {
  double accuracy = 0, completion = 0, chamfer = 0;
  double accuracy_rmse = 0, completion_rmse = 0, chamfer_rmse = 0;
  Similarity3 transform;  // the alignment applied to the estimate (after ICP)
};

// Nearest-neighbour distance from each query point to the cloud (k-d tree), unclipped.
std::vector<double> nearest_distances(const std::vector<Eigen::Vector3d>& queries,
                                      const std::vector<Eigen::Vector3d>& cloud);

// Throws fslam::Error when either cloud is empty or has non-finite points.
MapMetrics compute_map_metrics(const std::vector<Eigen::Vector3d>& estimate,
                               const std::vector<Eigen::Vector3d>& ground_truth, const Similarity3& est_to_gt = {},
                               const MapMetricsOptions& options = {});

}  // namespace fslam::eval
