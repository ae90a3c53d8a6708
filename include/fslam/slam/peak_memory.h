// The peak memory a SLAM run reports in its statistics (base::RunStats, stats.json).
#pragma once

#include <cstdint>

namespace fslam::slam {

// The process's resident-set high-water mark (getrusage), bytes; −1 when the system does not say.
int64_t peak_rss_bytes();
// The CUDA caching allocator's peak allocated bytes on the current device, or −1 without CUDA.
int64_t peak_cuda_bytes();

}  // namespace fslam::slam
