// Memory-efficient correlation lookup: the same output as CorrBlock without storing the volume.
//
// Level l of the volume is the correlation of the level-0 map of frame i with the second map average-pooled by 2^l
// (avg_pool2d is linear, so pooling the volume over (y2, x2) equals correlating with the pooled map). This variant
// keeps only the pooled feature maps and computes, for each pixel and each of the (2r+2)² bilinear corners of its
// window, the C-channel dot product on the fly. Output, coordinate convention and channel order are CorrBlock's.
//
// Backward: gradients to both feature maps (through the pooling, by autograd) and to the coordinates. On CPU it is
// deterministic: a first-map pixel gathers over its frame's edges in edge order, and the second map's gradient is
// accumulated per row of the pooled map by one thread, in edge and pixel order.
//
// Working memory: the pooled maps (≈ 4/3 of the maps), a channels-last copy of the first map, and the output; the
// backward needs nothing beyond the gradients it returns.
#pragma once

#include <ATen/core/Tensor.h>

#include "fslam/corr/corr_options.h"

namespace fslam::corr {

// The second map's pyramid as one channels-last tensor: fmaps [B, N, C, h, w] → [B, N, S, C], level l =
// avg_pool2d by 2, l times ((h >> l) × (w >> l) pixels, row-major), levels packed in order along S =
// Σ_l (h >> l)(w >> l). Differentiable (autograd through the pooling and the packing).
at::Tensor pack_pyramid(const at::Tensor& fmaps, int64_t levels);

// All levels as one differentiable op.
//   fmap1 [B, N, C, h, w] (any strides), pooled [B, N, S, C] = pack_pyramid(fmaps, options.levels) of the maps
//   of the second frames, coords [B, E, h, w, 2] pixels of frame jj at level 0 (level l uses coords / 2^l),
//   ii/jj int64 [E] frame indices in [0, N) → [B, E, levels·(2r+1)², h, w], level-major, each level as
//   corr_lookup. dtypes: float32/float64 on CPU; float32/float16/bfloat16 on CUDA with coords float32 there.
at::Tensor alt_corr_lookup(const at::Tensor& fmap1, const at::Tensor& pooled, const at::Tensor& coords,
                           const at::Tensor& ii, const at::Tensor& jj, const CorrOptions& options);

class AltCorrBlock {
 public:
  // fmaps [B, N, C, h, w]: keeps the pyramid of pooled maps (differentiable).
  explicit AltCorrBlock(const at::Tensor& fmaps, CorrOptions options = {});

  // coords [B, E, h, w, 2] pixels of frame jj at level 0, ii/jj int64 [E] → [B, E, levels·(2r+1)², h, w].
  at::Tensor operator()(const at::Tensor& coords, const at::Tensor& ii, const at::Tensor& jj) const;

  // The packed pyramid [B, N, S, C] (see pack_pyramid).
  const at::Tensor& pooled() const { return pooled_; }

 private:
  CorrOptions options_;
  at::Tensor fmaps_;   // [B, N, C, h, w]
  at::Tensor pooled_;  // [B, N, S, C]
};

}  // namespace fslam::corr
