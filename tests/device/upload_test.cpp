// Uploads: what the CPU can check is that a tensor already on its device is not copied (the CPU path of the BA and
// of the SLAM driver stays as it was); the pinned, asynchronous copy to CUDA runs only on a GPU.
#include "fslam/device/upload.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

namespace fslam::device {
namespace {

TEST(Upload, ATensorAlreadyOnTheDeviceIsReturnedAsItIs) {
  const at::Tensor host = at::arange(6, at::kDouble);
  const at::Tensor same = upload(host, c10::Device(c10::kCPU));
  EXPECT_TRUE(same.is_same(host));
}

}  // namespace
}  // namespace fslam::device
