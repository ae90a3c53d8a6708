// stats.json, the statistics a SLAM run writes beside its trajectory: written by `fslam slam` (slam/slam_outputs.cpp)
// and read by `fslam evaluate` (its frames / keyframes / FPS columns), both through this module.
//
//   {"flow_source": "network", "frames": 798, "keyframes": 62, "removed_keyframes": 9, "edges": 310,
//    "seconds": 41.2, "fps": 19.4,
//    "stages": {"motion_filter": {"seconds": 9.1, "fps": 87.7}, "frontend": {...}, "backend": {...},
//               "filler": {...}},
//    "peak_rss_bytes": 1073741824, "peak_cuda_bytes": -1, "host_syncs": 0, "message": ""}
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <string>

namespace fslam::base {

// Wall-clock seconds spent in each stage of a run.
struct StageTimes {
  double motion_filter = 0;  // encoding every frame and the motion filter's update
  double frontend = 0;       // initialisation, local BA updates, keyframe removal
  double backend = 0;        // global BA
  double filler = 0;         // posing the non-keyframes
};

struct RunStats {
  std::string flow_source;
  int64_t frames = 0;
  int64_t keyframes = 0;          // in the buffer at the end
  int64_t removed_keyframes = 0;  // redundant keyframes the frontend removed
  int64_t edges = 0;              // frontend graph edges at the end
  double seconds = 0;             // first frame to the end of the run
  StageTimes times;
  int64_t peak_rss_bytes = 0;    // resident set high-water mark of the process
  int64_t peak_cuda_bytes = -1;  // CUDA max allocated (−1 without a device)
  int64_t host_syncs = 0;        // device→host reads of the driver during the run
  std::string message;           // why the run stopped early ("" when it ran to the end)

  double fps() const { return seconds > 0 ? frames / seconds : 0; }
  // Frames per second of one stage alone (frames / its seconds; 0 when it took no time).
  double stage_fps(double stage_seconds) const { return stage_seconds > 0 ? frames / stage_seconds : 0; }
};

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
