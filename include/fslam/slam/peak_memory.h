// The peak memory a SLAM run reports in its statistics (base::RunStats, stats.json).
#pragma once

#include <c10/core/Device.h>

#include <cstdint>

namespace fslam::slam {

// The process's resident-set high-water mark (getrusage), bytes; −1 when the system does not say.
int64_t peak_rss_bytes();

// The CUDA caching allocator's peak allocated bytes on the device a run on `device` used (the index-less "cuda":
// the current device; device::cuda_statistics_device), or −1: without CUDA, for a run off CUDA, and while the allocator
// has not been initialised (nothing allocated on any GPU yet: asking it would throw and lose the run's result).
int64_t peak_cuda_bytes(const c10::Device& device);

}  // namespace fslam::slam
