// The benchmark datasets, one entry each: what `fslam slam --dataset`, the sequence readers (data/readers.h) and
// `fslam evaluate` know about a dataset — its name, the evaluation's sequence list, where a sequence keeps its ground
// truth and in which frame, its depth units and its fixed camera. Each of these rules is written here once.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "fslam/base/rigid3.h"
#include "fslam/base/trajectory.h"

namespace fslam::base {

enum class Dataset { kTum, kEuroc, kEth3d, kSevenScenes, kTartanAir };

struct BenchmarkSequence {
  std::string name;       // short name in the tables ("360", "MH01", "chess")
  std::string directory;  // the folder below the dataset root
};

struct DatasetInfo {
  Dataset id;
  std::string name;   // the value of --dataset: tum, euroc, eth3d, 7scenes, tartanair
  std::string title;  // "TUM RGB-D"
  // The evaluation's list (DROID-SLAM's evaluation_scripts); empty: the sequences are found below the root as the
  // folders holding `sequence_marker`, at most `marker_depth` levels down.
  std::vector<BenchmarkSequence> sequences;
  std::string sequence_marker;
  int marker_depth = 0;
  // The ground truth relative to a sequence folder (7-Scenes: one frame-XXXXXX.pose.txt per frame, this is empty).
  std::filesystem::path ground_truth;
  // The dense reference for the map metrics, relative to a sequence folder (7-Scenes: empty, fused from the
  // ground-truth depth, eval/depth_fusion.h).
  std::filesystem::path reference_cloud;
  double depth_scale = 0;  // depth image units per metre (TartanAir: 0, its depths are metric .npy files)
};

// The five datasets, in the order above.
const std::vector<DatasetInfo>& datasets();
// Throws fslam::Error naming the value and the known names.
const DatasetInfo& dataset_info(const std::string& name);
const DatasetInfo& dataset_info(Dataset id);
// "tum, euroc, eth3d, 7scenes or tartanair", for messages.
std::string dataset_names();

// 7-Scenes' published camera (Kinect v1, 640×480): fx = fy = 585, cx = 320, cy = 240; depth 65535 = invalid.
std::array<double, 4> seven_scenes_intrinsics();
constexpr double kSevenScenesInvalidDepth = 65535;
// TartanAir's camera, fx = fy = 320, cx = 320, cy = 240 at 640×480 (a 90° horizontal field of view); images of
// another size (`fslam synth --width/--height`) keep it scaled to their width: fx = fy = cx = W/2, cy = H/2.
std::array<double, 4> tartanair_intrinsics(int64_t width, int64_t height);

// A EuRoC sequence's mav0 folder: `sequence_dir`/mav0, or `sequence_dir` itself when it is one (the readers take
// either).
std::filesystem::path euroc_mav0(const std::filesystem::path& sequence_dir);
// Where a sequence keeps its ground truth (the dataset's `ground_truth` below the sequence, EuRoC's below its mav0).
std::filesystem::path ground_truth_path(const DatasetInfo& dataset, const std::filesystem::path& sequence_dir);

// EuRoC's camera poses from its body poses: T_WC = T_WB · T_BS (T_BS of cam0/sensor.yaml).
Trajectory euroc_world_from_cam(const Trajectory& world_from_body, const Rigid3d& body_from_cam);

struct GroundTruthOptions {
  double frame_rate = 30;    // 7-Scenes and TartanAir have no stamps: frame index / frame_rate
  bool index_stamps = true;  // TartanAir: give its poses those stamps (false: none, matched by index)
  bool euroc_cam0 = false;   // EuRoC: the cam0 poses (T_BS of mav0/cam0/sensor.yaml, when it exists) instead of the
                             //   body's
};

// The ground-truth trajectory of one sequence folder (camera→world): TUM and ETH3D groundtruth.txt, EuRoC
// mav0/state_groundtruth_estimate0/data.csv (body, or cam0), 7-Scenes' per-frame pose files, TartanAir's
// pose_left.txt in camera axes. Throws fslam::Error naming the missing or malformed file.
Trajectory read_ground_truth(const DatasetInfo& dataset, const std::filesystem::path& sequence_dir,
                             const GroundTruthOptions& options = {});

}  // namespace fslam::base
