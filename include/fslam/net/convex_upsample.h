// Convex up-sampling from the 1/8 grid to full resolution (RAFT / DROID-SLAM).
//
// Full-resolution pixel (8y + a, 8x + b) is a convex combination of the 3×3 grid neighbourhood of (y, x):
//   out(8y + a, 8x + b) = Σ_k softmax_k(mask[k, a, b, y, x]) · data(y + ky − 1, x + kx − 1),  k = 3·ky + kx,
// with zero padding at the border. The mask's 576 channels are ordered (k, a, b).
#pragma once

#include <ATen/core/Tensor.h>

namespace fslam::net {

// data [M, C, h, w], mask [M, 576, h, w] → [M, C, 8h, 8w].
at::Tensor convex_upsample(const at::Tensor& data, const at::Tensor& mask);

// Inverse depths [B, N, h, w] with masks [B, N, 576, h, w] → [B, N, 8h, 8w].
at::Tensor upsample_disparity(const at::Tensor& disps, const at::Tensor& mask);

}  // namespace fslam::net
