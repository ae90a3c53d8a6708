#include "fslam/device/cuda_device.h"

namespace fslam::device {

std::optional<c10::DeviceIndex> cuda_statistics_device(const c10::Device& device, c10::DeviceIndex current) {
  if (!device.is_cuda()) return std::nullopt;
  return device.has_index() ? device.index() : current;
}

}  // namespace fslam::device
