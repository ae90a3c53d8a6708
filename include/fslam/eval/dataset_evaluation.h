// `fslam evaluate`: the ATE (and map metrics, run speed) of every sequence of a dataset, as the paper's tables
// (Sim(3) alignment, evo association). docs/evaluation.md lists the layouts.
//
// Sequences (sub-directories of ROOT; `sequences` overrides the list, each entry a path below ROOT):
//   tum        rgbd_dataset_freiburg1_<360 desk desk2 floor plant room rpy teddy xyz>
//   euroc      MH_01_easy ... V2_03_difficult
//   7scenes    <chess fire heads office pumpkin redkitchen stairs>/seq-01 (the paper's mapping protocol)
//   eth3d      every sub-directory holding groundtruth.txt
//   tartanair  every directory below ROOT (up to 3 levels: <scene>/<Easy|Hard>/<Pxxx>) holding pose_left.txt
// Ground truth, in each dataset's own layout:
//   tum, eth3d groundtruth.txt (TUM format)
//   euroc      mav0/state_groundtruth_estimate0/data.csv in the body frame, as DROID-SLAM's test_euroc.py and
//              evo_ape compare it (the default, for numbers comparable with the literature); with euroc_cam0,
//              converted to the cam0 frame with T_BS of mav0/cam0/sensor.yaml (T_WC = T_WB·T_BS, the
//              geometrically exact comparison of a camera trajectory) when that file exists
//   7scenes    frame-XXXXXX.pose.txt (4×4 camera→world), stamps k / frame_rate (read_7scenes_trajectory)
//   tartanair  pose_left.txt (NED, axes reordered); stamps k / frame_rate when the estimate has stamps (both are the
//              data layer's convention, ReaderOptions::fps), else paired by index
// Results of sequence S (directory D below ROOT; F = D with '/' replaced by '_'): the first existing folder of
// RESULTS/D, RESULTS/S, RESULTS/F holds trajectory.txt (TUM, camera→world), keyframes.txt (the keyframes' poses),
// cloud.ply (the dense map) and stats.json (base/run_stats.h); RESULTS/D.txt, RESULTS/S.txt, RESULTS/F.txt are also
// accepted as the trajectory. A sequence without an estimate, or whose evaluation throws, is a failure: "-" in the
// tables, 0 in the AUC.
// Map metrics (map_metrics.h) run when `map` is set or any sequence's results hold cloud.ply: the estimated cloud
// is mapped into the ground-truth frame by the ATE's alignment (and optional ICP) and compared with the reference
// cloud: SEQ/<reference_cloud> when given, else the dataset's default — euroc mav0/pointcloud0/data.ply (the Vicon
// rooms' laser scan, with T_BS of mav0/pointcloud0/sensor.yaml applied when that file has one), 7scenes the
// ground-truth depth fused with the ground-truth poses (depth_fusion.h), the others SEQ/gt_cloud.ply.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fslam/base/run_stats_file.h"
#include "fslam/eval/auc.h"
#include "fslam/eval/depth_fusion.h"
#include "fslam/eval/map_metrics.h"
#include "fslam/eval/trajectory_metrics.h"

namespace fslam::eval {

struct DatasetEvalOptions {
  std::string dataset;                    // tum | euroc | eth3d | 7scenes | tartanair
  std::filesystem::path root;             // dataset root (ground truth)
  std::filesystem::path results;          // one folder per sequence (see above)
  std::vector<std::string> sequences;     // sub-directories of root to evaluate; empty: the dataset's list
  TrajectoryEvalOptions trajectory;       // Sim(3) + evo association by default
  bool keyframes = false;                 // evaluate keyframes.txt instead of trajectory.txt
  double frame_rate = 30.0;               // 7-Scenes / TartanAir ground-truth stamps: frame index / frame_rate
  bool euroc_cam0 = false;                // EuRoC: evaluate in the cam0 frame (T_BS) when sensor.yaml exists
  bool map = false;                       // map metrics for every sequence (also on when any results hold cloud.ply)
  std::filesystem::path reference_cloud;  // relative to each sequence folder; empty: the dataset's default
  MapMetricsOptions map_metrics;
  DepthFusionOptions fusion;  // 7-Scenes reference clouds
  double auc_tau = 0.08;      // metres (ETH3D: 8 cm)
  AucDefinition auc_definition = AucDefinition::kEth3d;
  void check() const;
};

struct SequenceResult {
  std::string name;       // short name shown in the table
  std::string directory;  // sub-directory of the root
  bool ok = false;
  std::string error;  // why the trajectory evaluation failed
  std::size_t pairs = 0;
  double scale = 1;
  ErrorStatistics stats;
  std::optional<MapMetrics> map;          // when map metrics ran and succeeded
  std::string map_error;                  // why they failed (map metrics on, no map)
  std::optional<base::RunStatsFile> run;  // stats.json, when present and readable
  std::string run_error;                  // why stats.json could not be read
};

struct DatasetEvaluation {
  std::string dataset;
  std::string alignment;
  bool keyframes = false;
  std::vector<SequenceResult> sequences;
  std::size_t succeeded = 0;
  double mean_rmse = 0;       // over the sequences that succeeded
  bool has_map = false;       // map columns shown
  double max_distance = 0.5;  // the map metrics' clipping distance
  int icp_iterations = 0;
  std::size_t map_succeeded = 0;
  double mean_accuracy = 0, mean_completion = 0, mean_chamfer = 0;  // over the sequences with a map result
  bool has_fps = false;                                             // some sequence has stats.json with fps
  std::size_t fps_count = 0;
  double mean_fps = 0;
  std::optional<double> auc;  // eth3d only
  double auc_tau = 0.08;
  AucDefinition auc_definition = AucDefinition::kEth3d;
};

DatasetEvaluation evaluate_dataset(const DatasetEvalOptions& options);

// | sequence | pairs | ATE RMSE [m] | scale | [Acc. | Comp. | Cf.] [| FPS] |, then "avg (k/N)" over the
// sequences that succeeded (each column over those with a value), the AUC line, and the reasons of failures.
std::string to_markdown(const DatasetEvaluation& evaluation);
// sequence,pairs,ate_rmse_m,ate_mean_m,ate_median_m,ate_max_m,scale,status[,accuracy_m,completion_m,chamfer_m,
// accuracy_rmse_m,completion_rmse_m,chamfer_rmse_m][,frames,keyframes,fps] — missing values are empty; an "avg" row;
// for ETH3D an "auc" row (the AUC in the ate_rmse_m column, its definition in the status column).
std::string to_csv(const DatasetEvaluation& evaluation);

}  // namespace fslam::eval
