// CUDA kernels of the fused BA implementation on raw device memory (no LibTorch): thin drivers that map threads
// onto the per-(edge, pixel) functions of fused_pixel.h. Each launches asynchronously on `stream` and returns the
// launch error (cudaSuccess when the launch was accepted). T is float or double.
#pragma once

#include <cuda_runtime_api.h>

#include <cstdint>

#include "fused_pixel.h"

namespace fslam::ba::kernels {

// One thread per pixel of B·E·hw; `geometry` is the device array of B·E EdgeGeometry.
template <typename T>
cudaError_t linearize_flow(const fused::EdgeGeometry* geometry, const fused::PixelConstants& constants,
                           const fused::LinearizationData<T>& data, int64_t pixels, cudaStream_t stream);
template <typename T>
cudaError_t linearize_geometry(const fused::EdgeGeometry* geometry, const fused::PixelConstants& constants,
                               const fused::LinearizationData<T>& data, int64_t pixels, cudaStream_t stream);

// One thread per (edge, pixel) of `edges`·hw: the per-pixel terms of PixelTermData.
template <typename T>
cudaError_t pixel_terms(const fused::PixelTermData<T>& data, int64_t edges, int64_t hw, int64_t rows,
                        cudaStream_t stream);

// One thread block per (edge, group): the edge's Hessian blocks h_out [edges, 3, 6, 6] (ii, ij, jj) and gradients
// v_out [edges, 2, 6], float64. Each block reduces its pixels in a fixed order (strided per-thread sums, then warp
// shuffles, then the warps in order): deterministic run to run.
template <typename T>
cudaError_t hessian_blocks(const fused::PixelTermData<T>& data, int64_t edges, int64_t hw, int64_t rows, double* h_out,
                           double* v_out, cudaStream_t stream);

}  // namespace fslam::ba::kernels
