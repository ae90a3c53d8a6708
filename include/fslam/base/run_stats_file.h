// stats.json, the statistics a SLAM run writes beside its trajectory (base/run_stats.h has the layout): written by
// `fslam slam` (slam/slam_outputs.cpp) and read by `fslam evaluate` (its frames / keyframes / FPS columns), both
// through this module.
//
//   {"flow_source": "network", "frames": 798, "keyframes": 62, "removed_keyframes": 9, "edges": 310,
//    "seconds": 41.2, "fps": 19.4,
//    "stages": {"motion_filter": {"seconds": 9.1, "fps": 87.7}, "frontend": {...}, "backend": {...},
//               "filler": {...}},
//    "peak_rss_bytes": 1073741824, "peak_cuda_bytes": -1, "host_syncs": 0, "message": ""}
#pragma once

#include <filesystem>
#include <optional>
#include <set>
#include <string>

#include "fslam/base/run_stats.h"

namespace fslam::base {

// The JSON text above (6 significant digits for the times and rates).
std::string format_run_stats(const RunStats& stats);
// Writes format_run_stats atomically (temporary file + rename).
void write_run_stats(const std::filesystem::path& path, const RunStats& stats);

// A stats.json as read back. fslam's files hold every key; the results of other tools, which `fslam evaluate` reads
// too, may hold any subset: absent keys keep RunStats' defaults and are not in `keys`; keys outside the schema are
// ignored.
struct RunStatsFile {
  RunStats stats;
  std::set<std::string> keys;  // the schema's top-level keys the file has
  std::optional<double> fps;   // "fps" as the file has it (fslam's: frames / seconds, 6 significant digits)

  bool has(const std::string& key) const { return keys.count(key) > 0; }
};

// Throws fslam::Error naming the file, and the key, when it cannot be read, is not a JSON object, or a key has the
// wrong type or range: counts are integers >= 0 (peak_cuda_bytes >= -1), seconds and fps finite and >= 0,
// flow_source and message strings, stages an object of {"seconds": ...}.
RunStatsFile read_run_stats(const std::filesystem::path& path);

}  // namespace fslam::base
