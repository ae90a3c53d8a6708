// `fslam evaluate`: the ATE of every sequence of a dataset, as the paper's tables (Sim(3), evo association).
//
// Ground truth is looked up under ROOT/<sequence>/ (first existing of the dataset's candidates):
//   tum       rgbd_dataset_freiburg1_<name>/groundtruth.txt (fr1: 360 desk desk2 floor plant room rpy teddy xyz)
//   euroc     <MH_01_easy ... V2_03_difficult>/mav0/state_groundtruth_estimate0/data.csv, converted from the body
//             to the cam0 frame with T_BS of mav0/cam0/sensor.yaml (T_WC = T_WB·T_BS) when that file exists
//   eth3d, 7scenes, tartanair
//             every sub-directory of ROOT holding groundtruth.txt (TUM format; for 7-Scenes convert the per-frame
//             poses to TUM first) or TartanAir's pose_left.txt (index-paired with the estimate), sorted by name
// The estimate of a sequence is the first existing of RESULTS/<dir>.txt, RESULTS/<name>.txt,
// RESULTS/<dir>/trajectory.txt, RESULTS/<name>/trajectory.txt (TUM, camera→world, as `fslam slam` writes).
// A sequence without estimate, or whose evaluation throws, is a failure: "-" in the tables, 0 in the AUC.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fslam/eval/auc.h"
#include "fslam/eval/trajectory_metrics.h"

namespace fslam::eval {

struct DatasetEvalOptions {
  std::string dataset;                 // tum | euroc | eth3d | 7scenes | tartanair
  std::filesystem::path root;          // dataset root (ground truth)
  std::filesystem::path results;       // estimated trajectories
  TrajectoryEvalOptions trajectory;    // Sim(3) + evo association by default
  bool euroc_cam0 = true;              // EuRoC: evaluate in the cam0 frame (T_BS) when sensor.yaml exists
  double auc_tau = 0.08;               // metres (ETH3D: 8 cm)
  AucDefinition auc_definition = AucDefinition::kDroidSum;
  void check() const;
};

struct SequenceResult {
  std::string name;       // short name shown in the table
  std::string directory;  // sub-directory of the root
  bool ok = false;
  std::string error;      // why it failed
  std::size_t pairs = 0;
  double scale = 1;
  ErrorStatistics stats;
};

struct DatasetEvaluation {
  std::string dataset;
  std::string alignment;
  std::vector<SequenceResult> sequences;
  std::size_t succeeded = 0;
  double mean_rmse = 0;      // over the sequences that succeeded
  std::optional<double> auc; // eth3d only
};

DatasetEvaluation evaluate_dataset(const DatasetEvalOptions& options);

// | sequence | pairs | ATE RMSE [m] | scale |, then "avg" (over the successful sequences, "k/N" shown); AUC line.
std::string to_markdown(const DatasetEvaluation& evaluation);
// sequence,pairs,ate_rmse_m,ate_mean_m,ate_median_m,ate_max_m,scale,status — failures have empty numbers.
std::string to_csv(const DatasetEvaluation& evaluation);

// T_BS (sensor → body, row-major 4×4 `data: [...]`) of a EuRoC sensor.yaml.
Eigen::Matrix4d read_euroc_sensor_extrinsics(const std::filesystem::path& sensor_yaml);

}  // namespace fslam::eval
