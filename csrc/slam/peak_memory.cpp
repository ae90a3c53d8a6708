#include "fslam/slam/peak_memory.h"

#include <sys/resource.h>

#if defined(FSLAM_SLAM_WITH_CUDA)
#include <c10/cuda/CUDACachingAllocator.h>
#include <c10/cuda/CUDAFunctions.h>
#endif

namespace fslam::slam {

int64_t peak_rss_bytes() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return -1;
  return static_cast<int64_t>(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

int64_t peak_cuda_bytes() {
#if defined(FSLAM_SLAM_WITH_CUDA)
  if (c10::cuda::device_count() == 0) return -1;
  const auto stats = c10::cuda::CUDACachingAllocator::getDeviceStats(c10::cuda::current_device());
  return stats.allocated_bytes[0].peak;
#else
  return -1;
#endif
}

}  // namespace fslam::slam
