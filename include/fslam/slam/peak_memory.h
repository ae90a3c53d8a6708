// The peak memory a SLAM run reports in its statistics (base::RunStats, stats.json).
#pragma once

#include <c10/core/Device.h>

#include <cstdint>
#include <optional>

namespace fslam::slam {

// The process's resident-set high-water mark (getrusage), bytes; −1 when the system does not say.
int64_t peak_rss_bytes();

// The CUDA device whose allocator statistics a run on `device` reports: none for a device that is not CUDA (a CPU
// run reports no CUDA peak even when the machine has a GPU), `current` for the index-less "cuda".
std::optional<c10::DeviceIndex> cuda_statistics_device(const c10::Device& device, c10::DeviceIndex current);

// The CUDA caching allocator's peak allocated bytes on the device a run on `device` used, or −1: without CUDA, for
// a run off CUDA, and while the allocator has not been initialised (nothing allocated on any GPU yet: asking it
// would throw and lose the run's result).
int64_t peak_cuda_bytes(const c10::Device& device);

}  // namespace fslam::slam
