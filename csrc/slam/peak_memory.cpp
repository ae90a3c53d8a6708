#include "fslam/slam/peak_memory.h"

#include <sys/resource.h>

#include <optional>

#include "fslam/device/cuda_device.h"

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

int64_t peak_cuda_bytes(const c10::Device& device) {
#if defined(FSLAM_SLAM_WITH_CUDA)
  if (!device.is_cuda() || c10::cuda::device_count() == 0) return -1;
  c10::cuda::CUDACachingAllocator::CUDAAllocator* allocator = c10::cuda::CUDACachingAllocator::get();
  if (allocator == nullptr || !allocator->initialized()) return -1;
  const std::optional<c10::DeviceIndex> index = device::cuda_statistics_device(device, c10::cuda::current_device());
  return c10::cuda::CUDACachingAllocator::getDeviceStats(*index).allocated_bytes[0].peak;
#else
  (void)device;
  return -1;
#endif
}

}  // namespace fslam::slam
