// CPU kernels of the correlation layer on raw, contiguous memory (T = float or double), parallel over pixels with
// at::parallel_for. Every output element is written by exactly one task, in a fixed order: results do not depend
// on the thread count. Layouts and conventions: corr_lookup.h, alt_corr_block.h, corr_window.h.
#pragma once

#include <cstdint>

#include "corr_window.h"

namespace fslam::corr::kernels {

// One pyramid level: volume [M, h, w, h2, w2], coords [M, h, w, 2] (sampled at coords · coord_scale) → out
// [M, D², h, w] with D = 2r+1, written at out + n·out_stride (so several levels can share one output tensor).
template <typename T>
void lookup_forward_cpu(const T* volume, const T* coords, T* out, int64_t M, int64_t h, int64_t w, int64_t h2,
                        int64_t w2, int64_t radius, T coord_scale, int64_t out_stride);

// grad_out (layout of the forward's out, same stride) → grad_volume [M, h, w, h2, w2] (fully written; null:
// skipped), grad_coords [M, h, w, 2] (coord_scale · gradient, written or, with accumulate, added; null: skipped).
template <typename T>
void lookup_backward_cpu(const T* volume, const T* coords, const T* grad_out, T* grad_volume, T* grad_coords, int64_t M,
                         int64_t h, int64_t w, int64_t h2, int64_t w2, int64_t radius, T coord_scale,
                         int64_t grad_out_stride, bool accumulate);

// fmap1 [B, N, h, w, C] (channels-last), pooled [B, N, S, C], coords [B, E, h, w, 2] (level-0 pixels), ii/jj [E]
// → out [B, E, levels·D², h, w].
template <typename T>
void alt_forward_cpu(const T* fmap1, const T* pooled, const T* coords, const int64_t* ii, const int64_t* jj, T* out,
                     const AltSizes& s);

// grad_out [B, E, levels·D², h, w] → grad_fmap1 [B, N, h, w, C], grad_pooled [B, N, S, C], grad_coords
// [B, E, h, w, 2]; each fully written, or skipped when null.
template <typename T>
void alt_backward_cpu(const T* fmap1, const T* pooled, const T* coords, const int64_t* ii, const int64_t* jj,
                      const T* grad_out, T* grad_fmap1, T* grad_pooled, T* grad_coords, const AltSizes& s);

}  // namespace fslam::corr::kernels
