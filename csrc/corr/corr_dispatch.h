// Device dispatch of the correlation kernels (private to fslam_corr): unwraps tensors that the public ops have
// already checked (contiguous, matching shapes and dtypes) and runs the CPU or the CUDA kernel. An unknown device
// is an error, never a fallback.
#pragma once

#include <ATen/core/Tensor.h>

#include <tuple>
#include <vector>

#include "corr_window.h"

namespace fslam::corr::detail {

// corr_lookup_pyramid: levels[l] [M, h, w, h_l, w_l] (contiguous), coords [M, h, w, 2] → [M, L·D², h, w], level l
// sampled at coords / 2^l.
at::Tensor lookup_forward(const std::vector<at::Tensor>& levels, const at::Tensor& coords, int64_t radius);
// → (gradient of each level, undefined where need_levels[l] is false; grad_coords or undefined).
std::tuple<std::vector<at::Tensor>, at::Tensor> lookup_backward(const std::vector<at::Tensor>& levels,
                                                                const at::Tensor& coords, const at::Tensor& grad_out,
                                                                int64_t radius, const std::vector<bool>& need_levels,
                                                                bool need_coords);

// alt_corr: fmap1 [B, N, h, w, C], pooled [B, N, S, C], coords [B, E, h, w, 2], ii/jj [E] → [B, E, L·D², h, w].
at::Tensor alt_forward(const at::Tensor& fmap1, const at::Tensor& pooled, const at::Tensor& coords,
                       const at::Tensor& ii, const at::Tensor& jj, const kernels::AltSizes& sizes);
// → (grad_fmap1 [B, N, h, w, C], grad_pooled [B, N, S, C], grad_coords), undefined where not needed.
std::tuple<at::Tensor, at::Tensor, at::Tensor> alt_backward(const at::Tensor& fmap1, const at::Tensor& pooled,
                                                            const at::Tensor& coords, const at::Tensor& ii,
                                                            const at::Tensor& jj, const at::Tensor& grad_out,
                                                            const kernels::AltSizes& sizes, bool need_fmap1,
                                                            bool need_pooled, bool need_coords);

// The CUDA halves (corr_cuda_dispatch.cpp; they throw fslam::Error when the CUDA kernels are not compiled in).
at::Tensor lookup_forward_cuda(const std::vector<at::Tensor>& levels, const at::Tensor& coords, int64_t radius);
std::tuple<std::vector<at::Tensor>, at::Tensor> lookup_backward_cuda(const std::vector<at::Tensor>& levels,
                                                                     const at::Tensor& coords,
                                                                     const at::Tensor& grad_out, int64_t radius,
                                                                     const std::vector<bool>& need_levels,
                                                                     bool need_coords);
at::Tensor alt_forward_cuda(const at::Tensor& fmap1, const at::Tensor& pooled, const at::Tensor& coords,
                            const at::Tensor& ii, const at::Tensor& jj, const kernels::AltSizes& sizes);
std::tuple<at::Tensor, at::Tensor, at::Tensor> alt_backward_cuda(const at::Tensor& fmap1, const at::Tensor& pooled,
                                                                 const at::Tensor& coords, const at::Tensor& ii,
                                                                 const at::Tensor& jj, const at::Tensor& grad_out,
                                                                 const kernels::AltSizes& sizes, bool need_fmap1,
                                                                 bool need_pooled, bool need_coords);

// Whether the CUDA kernels are compiled into this build.
bool cuda_kernels_compiled();

}  // namespace fslam::corr::detail
