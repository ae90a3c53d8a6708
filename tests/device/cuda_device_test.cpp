// Which CUDA allocator a call asks (the review of the CUDA paths, findings 1 and 2): none off CUDA, the current
// device for the index-less "cuda" (whose index −1 the allocator rejects: "Invalid device argument -1").
#include "fslam/device/cuda_device.h"

#include <gtest/gtest.h>

namespace fslam::device {
namespace {

TEST(CudaStatisticsDevice, ACpuCallAsksNoCudaAllocator) {
  EXPECT_FALSE(cuda_statistics_device(c10::Device(c10::kCPU), 0).has_value());
  EXPECT_FALSE(cuda_statistics_device(c10::Device(c10::kCPU), 2).has_value());
}

TEST(CudaStatisticsDevice, TheIndexlessDeviceIsTheCurrentOneAndAnIndexIsKept) {
  EXPECT_EQ(cuda_statistics_device(c10::Device(c10::kCUDA), 3), 3);
  EXPECT_EQ(cuda_statistics_device(c10::Device("cuda"), 0), 0);
  EXPECT_EQ(cuda_statistics_device(c10::Device(c10::kCUDA, 1), 3), 1);
  EXPECT_EQ(cuda_statistics_device(c10::Device("cuda:2"), 0), 2);
}

}  // namespace
}  // namespace fslam::device
