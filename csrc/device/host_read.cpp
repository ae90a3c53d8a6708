#include "fslam/device/host_read.h"

#include <ATen/ATen.h>

namespace fslam::device {
namespace {

thread_local int64_t reads = 0;

}  // namespace

int64_t host_reads() {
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

}  // namespace fslam::device
