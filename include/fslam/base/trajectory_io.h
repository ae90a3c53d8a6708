// Trajectory files: each format read and written here (TUM, EuRoC csv, KITTI, TartanAir), 7-Scenes pose files
// read, format detection.
//
// Formats (all poses camera→world):
// - TUM: `t tx ty tz qx qy qz qw` per line, `#` comment lines. Strict mode follows evo's reader (single spaces,
//   exactly 8 fields, no trailing delimiter, no blank lines); tolerant mode follows the TUM benchmark tools
//   (spaces, tabs and commas separate fields, runs of separators and trailing whitespace allowed, blank lines
//   skipped). Both require 8 numeric fields per data line.
// - EuRoC csv (`state_groundtruth_estimate0/data.csv`): `t_ns, px, py, pz, qw, qx, qy, qz[, more...]`, ≥ 8 comma
//   separated fields, `#` header; stamps are nanoseconds (divided by 1e9 as evo does).
// - KITTI: 12 numbers per line, the row-major 3×4 [R|t] of camera→world; no stamps (paired by index).
// - TartanAir `pose_left.txt`: `tx ty tz qx qy qz qw` per line in NED axes, no stamps (paired by index); the axes
//   are reordered to the camera convention (x ← y, y ← z, z ← x, DESIGN.md §3), the pose stays camera→world.
// - 7-Scenes: a seq-XX folder of per-frame `frame-XXXXXX.pose.txt` files, each a 4×4 camera→world matrix (4 rows
//   of 4 numbers). Frame k is the k-th `frame-*.color.png` in name order (the k-th pose file when the folder holds no
//   images) and gets the stamp k / frame_rate: the data layer's 7-Scenes reader stamps its frames the same way
//   (index / ReaderOptions::fps), so a SLAM run's trajectory pairs with this one by stamp.
// Nanosecond stamps in TUM files are detected (any stamp > 1e12, i.e. after the year 33000 when read as seconds)
// and converted to seconds unless StampUnit says otherwise. Quaternions are normalised on reading; KITTI and
// 7-Scenes rotations are projected onto SO(3). Every parse error names the file and the 1-based line.
#pragma once

#include <filesystem>
#include <string>

#include "fslam/base/trajectory.h"

namespace fslam::base {

enum class TrajectoryFormat { kAuto, kTum, kEuroc, kKitti, kTartanair };
enum class StampUnit { kAuto, kSeconds, kNanoseconds };

struct TrajectoryReadOptions {
  TrajectoryFormat format = TrajectoryFormat::kAuto;  // kAuto: detect_trajectory_format()
  bool strict_tum = false;                            // evo's strict TUM parsing instead of the TUM tools'
  StampUnit stamp_unit = StampUnit::kAuto;            // TUM stamps; EuRoC csv is always nanoseconds
};

// "tum", "euroc", "kitti", "tartanair", "auto" ⇄ enum; parse throws fslam::Error naming the value.
TrajectoryFormat parse_trajectory_format(const std::string& name);
std::string to_string(TrajectoryFormat format);

// From the extension (.csv → EuRoC) and the first data line: 12 whitespace-separated numbers → KITTI, ≥ 8
// comma-separated fields with an integer first field → EuRoC, 8 fields → TUM, 7 fields → TartanAir. Throws naming
// file and line otherwise.
TrajectoryFormat detect_trajectory_format(const std::filesystem::path& path);

Trajectory read_trajectory(const std::filesystem::path& path, const TrajectoryReadOptions& options = {});
Trajectory read_tum_trajectory(const std::filesystem::path& path, bool strict = false,
                               StampUnit stamp_unit = StampUnit::kAuto);
Trajectory read_euroc_trajectory(const std::filesystem::path& path);
Trajectory read_kitti_trajectory(const std::filesystem::path& path);
Trajectory read_tartanair_trajectory(const std::filesystem::path& path);
Trajectory read_7scenes_trajectory(const std::filesystem::path& seq_dir, double frame_rate = 30.0);
// One 4×4 camera→world matrix file (7-Scenes frame-XXXXXX.pose.txt), rotation projected onto SO(3).
Eigen::Matrix4d read_pose_matrix(const std::filesystem::path& path);

// Writers (atomic; what the matching reader reads back, to the last bit for the formats with 17 significant digits):
// - TUM: single spaces, stamps with 9 decimals, values with 17 significant digits; needs stamps.
// - EuRoC csv: a `#timestamp [ns],...` header, integer nanosecond stamps, w-first quaternions; needs stamps.
// - KITTI: the row-major 3×4 [R|t] with 17 significant digits; stamps are dropped.
// - TartanAir: NED axes, `%.12e` (the precision `fslam synth` has always written); stamps are dropped.
void write_tum_trajectory(const std::filesystem::path& path, const Trajectory& trajectory);
void write_euroc_trajectory(const std::filesystem::path& path, const Trajectory& trajectory);
void write_kitti_trajectory(const std::filesystem::path& path, const Trajectory& trajectory);
void write_tartanair_trajectory(const std::filesystem::path& path, const Trajectory& trajectory);
// The writer of `format`; kAuto names no format and is an error.
void write_trajectory(const std::filesystem::path& path, const Trajectory& trajectory, TrajectoryFormat format);
// The text write_tum_trajectory writes (needs stamps).
std::string format_tum_trajectory(const Trajectory& trajectory);

}  // namespace fslam::base
