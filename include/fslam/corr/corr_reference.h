// The plain LibTorch composite the kernels are tested and benchmarked against: matmul + avg_pool2d + grid_sample
// (align_corners = true, zeros padding) with the coordinate convention of corr_block.h. Differentiable by autograd.
#pragma once

#include <ATen/core/Tensor.h>

#include "fslam/corr/corr_options.h"

namespace fslam::corr {

// volume [M, h, w, h2, w2], coords [M, h, w, 2] → [M, (2r+1)², h, w], as corr_lookup.
at::Tensor reference_lookup(const at::Tensor& volume, const at::Tensor& coords, int64_t radius);

// The whole layer: fmaps [B, N, C, h, w], ii/jj [E], coords [B, E, h, w, 2] → [B, E, levels·(2r+1)², h, w].
at::Tensor reference_correlation(const at::Tensor& fmaps, const at::Tensor& ii, const at::Tensor& jj,
                                 const at::Tensor& coords, const CorrOptions& options);

}  // namespace fslam::corr
