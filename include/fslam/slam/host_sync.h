// Where the SLAM driver's host code meets its tensors: every read of a tensor value by the host (a branch on a
// motion-filter flow, a distance, a finiteness check, a snapshot of poses) and every upload of host data to the
// run's device goes through these functions.
//
// A read waits for the device's queued work (on CUDA: a device→host synchronisation, which stalls the queue). The
// driver's reads are counted by the one counter of the core (device/host_read.h), which also counts the reads of
// the network, the BA and the other core layers the driver calls: host_syncs() is the number of reads made by the
// calling thread so far, the core's included. Reads are counted on every device, CPU included, so that a CPU test
// sees the count a GPU run would have (docs/slam_gpu.md lists each one and why it remains). Uploads do not
// synchronise: a host tensor is staged in pinned memory and copied asynchronously on CUDA (a plain copy from
// pageable memory would make LibTorch wait for the device).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "fslam/device/host_read.h"
#include "fslam/device/upload.h"

namespace fslam::slam {

// Device→host reads of the calling thread so far: the driver's and the core's (device::host_reads()).
int64_t host_syncs();

// The value of a one-element tensor; `tensor` on the CPU in `dtype`, contiguous (each one counted read;
// device/host_read.h).
using device::read_bool;
using device::read_double;
using device::read_to_host;

// `tensor` on `device` without waiting for the device (device/upload.h: pinned staging and an asynchronous copy to
// CUDA; a tensor already there is returned as it is). The core's uploads use the same function.
using device::upload;

}  // namespace fslam::slam
