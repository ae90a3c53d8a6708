#include "fslam/device/upload.h"

#include <ATen/ATen.h>
#include <c10/core/DeviceGuard.h>

namespace fslam::device {

at::Tensor upload(const at::Tensor& tensor, const c10::Device& device) {
  if (tensor.device() == device) return tensor;
  if (!device.is_cuda() || !tensor.device().is_cpu()) return tensor.to(device);
  // Pinned memory belongs to the current CUDA device's context: the target's, not GPU 0's (the guard).
  const c10::DeviceGuard target_device(device);
  return tensor.pin_memory().to(device, /*non_blocking=*/true);
}

}  // namespace fslam::device
