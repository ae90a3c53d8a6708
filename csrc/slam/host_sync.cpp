#include "fslam/slam/host_sync.h"

#include <ATen/ATen.h>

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

}  // namespace fslam::slam
