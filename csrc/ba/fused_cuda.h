// The CUDA half of the fused BA implementation, on ATen tensors: uploads nothing but the per-edge geometry, runs
// the kernels of ba_cuda_kernels.cu on the current stream of the tensors' device. In a build without CUDA kernels
// every function but fused_cuda_compiled() throws fslam::Error.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "fused_pixel.h"
#include "fslam/ba/residuals.h"

namespace fslam::ba {

// Whether this build has the CUDA kernels linked in.
bool fused_cuda_compiled();

// The two passes of linearize_fused on CUDA pointers (`geometry`: the EdgeGeometry array as bytes on the device;
// `pixels` = B·E·hw). T is float or double.
template <typename T>
void linearize_flow_cuda(const at::Tensor& geometry, const fused::PixelConstants& constants,
                         const fused::LinearizationData<T>& data, int64_t pixels);
template <typename T>
void linearize_geometry_cuda(const at::Tensor& geometry, const fused::PixelConstants& constants,
                             const fused::LinearizationData<T>& data, int64_t pixels);

// The per-edge Hessian blocks (h_out [edges, 3, 6, 6], v_out [edges, 2, 6]) and the per-pixel terms of `data`, all
// CUDA pointers on the device of `like`, by our kernels (edge_terms_fused prepares them).
template <typename T>
void edge_terms_cuda(const at::Tensor& like, const fused::PixelTermData<T>& data, int64_t edges, int64_t hw,
                     int64_t rows, double* h_out, double* v_out);

}  // namespace fslam::ba
