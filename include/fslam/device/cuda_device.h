// Which CUDA device a call on a c10::Device means. The index-less "cuda" is the current device (what LibTorch
// allocates on), but the CUDA allocator's statistics take an explicit index and reject −1: every caller that asks
// them (the benchmarks' peak memory, a SLAM run's stats.json) resolves the device here first.
#pragma once

#include <c10/core/Device.h>

#include <optional>

namespace fslam::device {

// The CUDA device whose allocator a call on `device` uses: none for a device that is not CUDA (a CPU run asks no
// CUDA allocator, even on a machine with a GPU), `current` for the index-less "cuda", the index otherwise.
std::optional<c10::DeviceIndex> cuda_statistics_device(const c10::Device& device, c10::DeviceIndex current);

}  // namespace fslam::device
