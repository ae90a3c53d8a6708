// All-pairs correlation volume with a pyramid and windowed lookup (the paper's "4D Correlation Volume", DESIGN.md
// §4 corr/).
//
// For an edge e = (i, j) = (ii[e], jj[e]) of batch b, level 0 of the volume is
//   V0[b, e, y, x, y2, x2] = s · <fmaps[b, i, :, y, x], fmaps[b, j, :, y2, x2]>,
// s = 1/16 (DROID-SLAM: both maps divided by 4) or 1/sqrt(C) (CorrOptions::scale), computed by batched matrix
// products; level l is avg_pool2d(·, 2) of level l−1 over (y2, x2) (sizes floored). The lookup at coordinates
// coords [B, E, h, w, 2] (pixels (x, y) of frame j at level 0) samples level l at coords / 2^l (DROID-SLAM's
// convention, kept for fidelity: it is not the half-pixel-corrected position of a pooled pixel), a (2r+1)² window
// per level (see corr_lookup.h), and concatenates the levels: [B, E, levels·(2r+1)², h, w].
//
// Memory: the volume holds B·E·(h·w)² values at level 0 (≈ 4/3 of that with the pyramid); use AltCorrBlock
// (alt_corr_block.h) when that does not fit.
#pragma once

#include <ATen/core/Tensor.h>

#include <vector>

#include "fslam/corr/corr_options.h"

namespace fslam::corr {

// fmap1, fmap2 [M, C, h, w] (same dtype and device) → [M, h, w, h, w] scaled products (differentiable).
at::Tensor all_pairs_correlation(const at::Tensor& fmap1, const at::Tensor& fmap2, double factor);

class CorrBlock {
 public:
  // fmaps [B, N, C, h, w] float; ii, jj int64 [E] frame indices in [0, N). Builds and stores the pyramid.
  CorrBlock(const at::Tensor& fmaps, const at::Tensor& ii, const at::Tensor& jj, CorrOptions options = {});

  // coords [B, E, h, w, 2] → [B, E, levels·(2r+1)², h, w], differentiable w.r.t. fmaps and coords.
  at::Tensor operator()(const at::Tensor& coords) const;

  // Level l: [B·E, h, w, h >> l, w >> l].
  const std::vector<at::Tensor>& pyramid() const { return pyramid_; }
  const CorrOptions& options() const { return options_; }

 private:
  CorrOptions options_;
  int64_t batch_ = 0, edges_ = 0, height_ = 0, width_ = 0;
  std::vector<at::Tensor> pyramid_;
};

}  // namespace fslam::corr
