// Device→host reads: every place where the host code of the core (geom, corr, ba, net), the trainer or the SLAM
// driver reads tensor values back goes through these functions, which count the read.
//
// On CUDA a read waits for the device's queued work (a synchronisation: the queue stalls until the host has the
// value). Reads are counted on every device, the CPU included, so that a CPU test sees the count a GPU run has; the
// count of a piece of code is deterministic and exact when all its reads come through here (tests/train/
// host_reads_test.cpp fixes those of a network update, a BA call and a training step). Not reads, not counted:
// values of tensors that live on the host by contract (edge lists, a host copy already read), argument checks
// through device::check_values (asserted on a GPU without a synchronisation; read only on the CPU) and uploads
// (device::upload).
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/ScalarType.h>

#include <cstdint>

namespace fslam::device {

// Reads made by the calling thread so far (per thread: a SLAM run or a training step runs on one thread, and tests
// running side by side must not see each other's reads).
int64_t host_reads();

// The value of a one-element tensor (one read).
double read_double(const at::Tensor& scalar);
bool read_bool(const at::Tensor& scalar);
// `tensor` on the CPU in `dtype`, contiguous (one read, whatever its size; shares storage with a CPU input that needs
// no conversion, so treat it as read-only).
at::Tensor read_to_host(const at::Tensor& tensor, at::ScalarType dtype);

}  // namespace fslam::device
