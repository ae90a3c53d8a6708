// Bilinear window lookup in a stored correlation volume (one pyramid level), as a differentiable op.
//
// volume [M, h, w, h2, w2]: volume[m, y, x] is the correlation of pixel (x, y) of the first map with every pixel
// of the (pooled) second map. coords [M, h, w, 2]: for each first-map pixel a position (x, y) in the second map's
// pixels of this level (pixel centres at integers). The output [M, (2r+1)², h, w] holds the volume sampled
// bilinearly at (x + dx, y + dy), dx, dy ∈ {−r … r}; channel (dx + r)·(2r+1) + (dy + r), i.e. x-offset-major as
// DROID-SLAM. Samples whose bilinear corners fall outside the volume read those corners as 0 (grid_sample's zeros
// padding with align_corners = true).
//
// Gradients flow to the volume and to the coordinates (the derivative of the bilinear interpolant; at integer
// coordinates the one-sided derivative towards +x/+y, as grid_sample). The backward is deterministic: every
// first-map pixel owns its slab of the volume gradient.
//
// Devices and dtypes: CPU float32/float64 (parallel over pixels with at::parallel_for); CUDA float32, float16,
// bfloat16 (fp32 accumulation). coords have the volume's dtype, or float32 when the volume is float16/bfloat16.
#pragma once

#include <ATen/core/Tensor.h>

#include <vector>

namespace fslam::corr {

at::Tensor corr_lookup(const at::Tensor& volume, const at::Tensor& coords, int64_t radius);

// All levels of a pyramid in one op, written straight into one output: levels[l] [M, h, w, h_l, w_l] (same dtype
// and device), coords [M, h, w, 2] in level-0 pixels → [M, L·(2r+1)², h, w], level l sampled at coords / 2^l
// (DROID-SLAM's convention; corr_block.h) into channels [l·(2r+1)², (l+1)·(2r+1)²).
at::Tensor corr_lookup_pyramid(const std::vector<at::Tensor>& levels, const at::Tensor& coords, int64_t radius);

}  // namespace fslam::corr
