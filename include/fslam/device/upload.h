// Host data to a tensor's device without waiting for the device. A plain LibTorch copy from pageable host memory to
// CUDA makes the host wait for the device's queue; the core's per-step uploads (the BA's edge geometry, its host
// solver's update) and the SLAM driver's (frames, edge indices) go through here instead.
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

namespace fslam::device {

// `tensor` on `device`: a host tensor goes to CUDA through pinned staging and an asynchronous copy (the caching
// host allocator keeps the pinned block until the copy has used it, so the host may reuse `tensor` at once); a
// tensor already on `device` is returned as it is; any other move is LibTorch's plain copy.
at::Tensor upload(const at::Tensor& tensor, const c10::Device& device);

}  // namespace fslam::device
