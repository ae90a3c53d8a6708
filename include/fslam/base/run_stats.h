// The statistics of a SLAM run: what the driver (slam/slam_system.h) reports and stats.json holds beside the
// trajectory (base/run_stats_file.h reads and writes it). Header-only (library fslam_run_stats): the SLAM core,
// which links no fslam_base, reports them in the type that everything above reads.
#pragma once

#include <cstdint>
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

}  // namespace fslam::base
