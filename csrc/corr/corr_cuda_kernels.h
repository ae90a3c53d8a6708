// CUDA kernels of the correlation layer on raw device memory (no LibTorch): the caller passes contiguous device
// pointers, sizes and the stream to run on. Inputs are float32, float16 or bfloat16 (`CudaScalar`); coordinates
// and every accumulation are float32. Layouts and conventions as the CPU kernels (corr_cpu_kernels.h,
// corr_window.h). Each function launches asynchronously on `stream` and returns the launch error (cudaSuccess when
// the launch was accepted).
#pragma once

#include <cuda_runtime_api.h>

#include <cstdint>

#include "corr_window.h"

namespace fslam::corr::kernels {

enum class CudaScalar { kFloat32, kFloat16, kBFloat16 };

// Largest radius the CUDA kernels take: (2r+2)² corners must fit one thread block.
inline constexpr int64_t kCudaMaxRadius = 15;

// One level: volume [M, h, w, h2, w2] sampled at coords · coord_scale → out [M, D², h, w] at out + n·out_stride
// (elements of the output type).
cudaError_t lookup_forward_cuda(CudaScalar type, const void* volume, const float* coords, void* out, int64_t M,
                                int64_t h, int64_t w, int64_t h2, int64_t w2, int64_t radius, float coord_scale,
                                int64_t out_stride, cudaStream_t stream);

// grad_out with the forward's layout and stride; grad_volume (volume's type, zeroed by the caller; null: skipped);
// grad_coords [M, h, w, 2] float32 (coord_scale · gradient, written or with accumulate added; null: skipped). Each
// pixel owns its volume slab and its coordinates: no atomics, deterministic.
cudaError_t lookup_backward_cuda(CudaScalar type, const void* volume, const float* coords, const void* grad_out,
                                 void* grad_volume, float* grad_coords, int64_t M, int64_t h, int64_t w, int64_t h2,
                                 int64_t w2, int64_t radius, float coord_scale, int64_t grad_out_stride,
                                 bool accumulate, cudaStream_t stream);

// fmap1 [B, N, h, w, C], pooled [B, N, S, C], coords [B, E, h, w, 2], ii/jj [E] (device) → out [B, E, L·D², h, w].
cudaError_t alt_forward_cuda(CudaScalar type, const void* fmap1, const void* pooled, const float* coords,
                             const int64_t* ii, const int64_t* jj, void* out, const AltSizes& sizes,
                             cudaStream_t stream);

// grad_fmap1 [B, N, h, w, C] and grad_pooled [B, N, S, C] float32, zeroed by the caller, accumulated with
// atomicAdd (order not deterministic on the GPU); grad_coords [B, E, h, w, 2] float32, written (deterministic).
// Any of the three may be null.
cudaError_t alt_backward_cuda(CudaScalar type, const void* fmap1, const void* pooled, const float* coords,
                              const int64_t* ii, const int64_t* jj, const void* grad_out, float* grad_fmap1,
                              float* grad_pooled, float* grad_coords, const AltSizes& sizes, cudaStream_t stream);

}  // namespace fslam::corr::kernels
