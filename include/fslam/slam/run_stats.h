// Statistics of a SLAM run: counts, time per stage, frames per second and peak memory.
#pragma once

#include <cstdint>
#include <string>

namespace fslam::slam {

// Wall-clock seconds spent in each stage.
struct StageTimes {
  double motion_filter = 0;  // encoding every frame and the motion filter's update
  double frontend = 0;       // initialisation, local BA updates, keyframe removal
  double backend = 0;        // global BA
  double filler = 0;         // posing the non-keyframes
};

struct SlamStats {
  int64_t frames = 0;
  int64_t keyframes = 0;          // in the buffer at the end
  int64_t removed_keyframes = 0;  // redundant keyframes the frontend removed
  int64_t edges = 0;              // frontend graph edges at the end
  double seconds = 0;             // first track() to the end of finish()
  StageTimes times;
  int64_t peak_rss_bytes = 0;    // resident set high-water mark of the process
  int64_t peak_cuda_bytes = -1;  // CUDA max allocated (−1 without a device)
  int64_t host_syncs = 0;        // device→host reads of the driver during the run (host_sync.h)
  std::string flow_source;
  std::string message;  // why the run stopped early ("" when it ran to the end)

  double fps() const { return seconds > 0 ? frames / seconds : 0; }
  // Frames per second of one stage alone (frames / its seconds; 0 when it took no time).
  double stage_fps(double stage_seconds) const { return stage_seconds > 0 ? frames / stage_seconds : 0; }
  std::string to_json() const;
};

// The process's resident-set high-water mark (getrusage), bytes.
int64_t peak_rss_bytes();
// The CUDA caching allocator's peak allocated bytes on the current device, or −1 without CUDA.
int64_t peak_cuda_bytes();

}  // namespace fslam::slam
