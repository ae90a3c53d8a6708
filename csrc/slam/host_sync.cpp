#include "fslam/slam/host_sync.h"

#include <ATen/ATen.h>
#include <c10/core/DeviceGuard.h>

namespace fslam::slam {
namespace {

// Per thread: a driver runs on one thread, and tests running side by side must not see each other's reads.
thread_local int64_t reads = 0;

}  // namespace

int64_t host_syncs() {
  return reads;
}

double read_double(const at::Tensor& scalar) {
  ++reads;
  return scalar.item<double>();
}

bool read_bool(const at::Tensor& scalar) {
  ++reads;
  return scalar.item<bool>();
}

at::Tensor read_to_host(const at::Tensor& tensor, at::ScalarType dtype) {
  ++reads;
  return tensor.to(at::kCPU, dtype).contiguous();
}

at::Tensor upload(const at::Tensor& tensor, const c10::Device& device) {
  if (tensor.device() == device) return tensor;
  if (!device.is_cuda() || !tensor.device().is_cpu()) return tensor.to(device);
  // Pinned memory belongs to the current CUDA device's context: the run's device, not GPU 0 (the guard). The caching
  // host allocator keeps the pinned block until the asynchronous copy has used it.
  const c10::DeviceGuard run_device(device);
  return tensor.pin_memory().to(device, /*non_blocking=*/true);
}

}  // namespace fslam::slam
