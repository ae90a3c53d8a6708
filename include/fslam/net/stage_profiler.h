// Time per stage of the training step and the SLAM update, for the benchmarks. The code marks its stages with
// LibTorch's user scopes, `RECORD_USER_SCOPE("fslam::<stage>")` (ATen/record_function.h), which cost one branch
// while nobody observes them and also show up in LibTorch's profiler traces; a StageProfiler observes the scopes
// of its own thread while it is alive.
//
// Times are exclusive: a stage nested inside another is subtracted from the outer one, so the stages of a call add
// up to at most its wall time (the rest is work outside any stage). On CUDA the profiler waits for the device at
// every scope's start and end, so the work queued inside a stage is charged to it; that removes the overlap of
// host and device work, and the sum of the stages then exceeds an unobserved call's time a little.
#pragma once

#include <c10/core/Device.h>

#include <cstdint>
#include <map>
#include <string>

namespace fslam::net {

class StageProfiler {
 public:
  // Observes the calling thread's fslam:: user scopes, waiting for `device` at their boundaries.
  explicit StageProfiler(const c10::Device& device);
  ~StageProfiler();
  StageProfiler(const StageProfiler&) = delete;
  StageProfiler& operator=(const StageProfiler&) = delete;

  // Exclusive wall time per stage since construction or the last reset(), ms; names without the "fslam::" prefix.
  std::map<std::string, double> stage_ms() const;
  // How often each stage ran in that time.
  std::map<std::string, int64_t> stage_calls() const;
  void reset();
};

}  // namespace fslam::net
