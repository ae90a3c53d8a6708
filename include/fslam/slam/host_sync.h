// Where the SLAM driver's host code meets its tensors: every read of a tensor value by the host (a branch on a
// motion-filter flow, a distance, a finiteness check, a snapshot of poses) and every upload of host data to the
// run's device goes through these functions.
//
// A read waits for the device's queued work (on CUDA: a device→host synchronisation, which stalls the queue), so the
// driver counts them: host_syncs() is the number of reads made by the calling thread so far. Reads are counted on
// every device, CPU included, so that a CPU test sees the count a GPU run would have (docs/slam_gpu.md lists each
// one and why it remains). Uploads do not synchronise: a host tensor is staged in pinned memory and copied
// asynchronously on CUDA (a plain copy from pageable memory would make LibTorch wait for the device).
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <cstdint>

#include "fslam/device/upload.h"

namespace fslam::slam {

// Device→host reads of the calling thread so far.
int64_t host_syncs();

// The value of a one-element tensor (counted).
double read_double(const at::Tensor& scalar);
bool read_bool(const at::Tensor& scalar);
// `tensor` on the CPU in `dtype`, contiguous (counted once, whatever its size; shares storage with a CPU input
// that needs no conversion, so treat it as read-only).
at::Tensor read_to_host(const at::Tensor& tensor, at::ScalarType dtype);

// `tensor` on `device` without waiting for the device (device/upload.h: pinned staging and an asynchronous copy to
// CUDA; a tensor already there is returned as it is). The core's uploads use the same function.
using device::upload;

}  // namespace fslam::slam
