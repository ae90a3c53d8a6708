#include <cuda_bf16.h>
#include <cuda_fp16.h>

#include "corr_cuda_kernels.h"

namespace fslam::corr::kernels {
namespace {

__device__ __forceinline__ float to_float(float v) {
  return v;
}
__device__ __forceinline__ float to_float(__half v) {
  return __half2float(v);
}
__device__ __forceinline__ float to_float(__nv_bfloat16 v) {
  return __bfloat162float(v);
}

template <typename T>
__device__ __forceinline__ T from_float(float v);
template <>
__device__ __forceinline__ float from_float<float>(float v) {
  return v;
}
template <>
__device__ __forceinline__ __half from_float<__half>(float v) {
  return __float2half(v);
}
template <>
__device__ __forceinline__ __nv_bfloat16 from_float<__nv_bfloat16>(float v) {
  return __float2bfloat16(v);
}

template <typename T>
__device__ __forceinline__ float corner_value(const T* slab, const Window<float>& win, int64_t i, int64_t j, int64_t h2,
                                              int64_t w2) {
  const int64_t x1 = win.x0 + i, y1 = win.y0 + j;
  return inside(x1, y1, h2, w2) ? to_float(slab[y1 * w2 + x1]) : 0.0f;
}

template <typename T>
__global__ void lookup_forward_kernel(const T* __restrict__ volume, const float* __restrict__ coords,
                                      T* __restrict__ out, int64_t M, int64_t h, int64_t w, int64_t h2, int64_t w2,
                                      int64_t radius, float coord_scale, int64_t out_stride) {
  const int64_t hw = h * w;
  const int64_t pix = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (pix >= M * hw) return;
  const int64_t n = pix / hw, p = pix % hw, D = 2 * radius + 1;
  const Window<float> win =
      make_window<float>(coords[2 * pix] * coord_scale, coords[2 * pix + 1] * coord_scale, radius, h2, w2);
  const T* slab = volume + pix * h2 * w2;
  T* o = out + n * out_stride + p;
  const float w00 = (1.0f - win.dx) * (1.0f - win.dy), w10 = win.dx * (1.0f - win.dy);
  const float w01 = (1.0f - win.dx) * win.dy, w11 = win.dx * win.dy;
  for (int64_t a = 0; a < D; ++a) {
    for (int64_t b = 0; b < D; ++b) {
      const float value =
          w00 * corner_value(slab, win, a, b, h2, w2) + w10 * corner_value(slab, win, a + 1, b, h2, w2) +
          w01 * corner_value(slab, win, a, b + 1, h2, w2) + w11 * corner_value(slab, win, a + 1, b + 1, h2, w2);
      o[(a * D + b) * hw] = from_float<T>(value);
    }
  }
}

template <typename T>
__global__ void lookup_backward_kernel(const T* __restrict__ volume, const float* __restrict__ coords,
                                       const T* __restrict__ grad_out, T* __restrict__ grad_volume,
                                       float* __restrict__ grad_coords, int64_t M, int64_t h, int64_t w, int64_t h2,
                                       int64_t w2, int64_t radius, float coord_scale, int64_t grad_out_stride,
                                       bool accumulate) {
  const int64_t hw = h * w;
  const int64_t pix = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (pix >= M * hw) return;
  const int64_t n = pix / hw, p = pix % hw, D = 2 * radius + 1, K = D + 1;
  const Window<float> win =
      make_window<float>(coords[2 * pix] * coord_scale, coords[2 * pix + 1] * coord_scale, radius, h2, w2);
  const T* go = grad_out + n * grad_out_stride + p;
  if (grad_volume != nullptr) {
    T* g = grad_volume + pix * h2 * w2;
    for (int64_t i = 0; i < K; ++i) {
      for (int64_t j = 0; j < K; ++j) {
        const int64_t x1 = win.x0 + i, y1 = win.y0 + j;
        if (inside(x1, y1, h2, w2))
          g[y1 * w2 + x1] = from_float<T>(corner_grad<float>(go, hw, D, win.dx, win.dy, i, j));
      }
    }
  }
  if (grad_coords != nullptr) {
    const T* slab = volume + pix * h2 * w2;
    float sx = 0.0f, sy = 0.0f;
    for (int64_t a = 0; a < D; ++a) {
      for (int64_t b = 0; b < D; ++b) {
        const float t = to_float(go[(a * D + b) * hw]);
        const float v00 = corner_value(slab, win, a, b, h2, w2), v10 = corner_value(slab, win, a + 1, b, h2, w2);
        const float v01 = corner_value(slab, win, a, b + 1, h2, w2);
        const float v11 = corner_value(slab, win, a + 1, b + 1, h2, w2);
        sx += t * ((1.0f - win.dy) * (v10 - v00) + win.dy * (v11 - v01));
        sy += t * ((1.0f - win.dx) * (v01 - v00) + win.dx * (v11 - v10));
      }
    }
    grad_coords[2 * pix] = (accumulate ? grad_coords[2 * pix] : 0.0f) + coord_scale * sx;
    grad_coords[2 * pix + 1] = (accumulate ? grad_coords[2 * pix + 1] : 0.0f) + coord_scale * sy;
  }
}

struct Level {
  int64_t h2, w2, offset;
  float scale;
};

__device__ __forceinline__ Level level_of(const AltSizes& s, int64_t l) {
  int64_t offset = 0;
  for (int64_t k = 0; k < l; ++k) offset += (s.h >> k) * (s.w >> k);
  return {s.h >> l, s.w >> l, offset, 1.0f / static_cast<float>(int64_t{1} << l)};
}

__device__ __forceinline__ int64_t packed_pixels(const AltSizes& s) {
  const Level last = level_of(s, s.levels - 1);
  return last.offset + last.h2 * last.w2;
}

// The largest block of the memory-efficient kernels: one pixel's (2r+2)² corners at kCudaMaxRadius. Their launch
// bounds make the compiler fit that many threads' registers into one block (a kernel compiled for smaller blocks may
// need more and fail to launch at a large radius: cudaErrorLaunchOutOfResources).
constexpr int kMaxCornerThreads = static_cast<int>((2 * kCudaMaxRadius + 2) * (2 * kCudaMaxRadius + 2));
static_assert(kMaxCornerThreads <= 1024, "one pixel's corners must fit a CUDA thread block");

// Block: threadIdx.x = corner (K² of them), threadIdx.y = pixel of the block. Shared: the corner dots of each pixel.
template <typename T>
__global__ void __launch_bounds__(kMaxCornerThreads)
    alt_forward_kernel(const T* __restrict__ fmap1, const T* __restrict__ pooled, const float* __restrict__ coords,
                       const int64_t* __restrict__ ii, const int64_t* __restrict__ jj, T* __restrict__ out,
                       AltSizes s) {
  extern __shared__ float shared[];
  const int64_t hw = s.h * s.w, D = 2 * s.radius + 1, K = D + 1, KK = K * K, C = s.C;
  const int64_t k = threadIdx.x;
  const int64_t pix = blockIdx.x * static_cast<int64_t>(blockDim.y) + threadIdx.y;
  const bool valid = pix < s.B * s.E * hw;
  float* v = shared + threadIdx.y * KK;
  const int64_t S = packed_pixels(s);
  for (int64_t l = 0; l < s.levels; ++l) {
    const Level lv = level_of(s, l);
    Window<float> win;
    if (valid) {
      const int64_t b = pix / (s.E * hw), e = (pix / hw) % s.E, p = pix % hw;
      win = make_window<float>(coords[2 * pix] * lv.scale, coords[2 * pix + 1] * lv.scale, s.radius, lv.h2, lv.w2);
      const int64_t x1 = win.x0 + k / K, y1 = win.y0 + k % K;
      float acc = 0.0f;
      if (inside(x1, y1, lv.h2, lv.w2)) {
        const T* f1 = fmap1 + ((b * s.N + ii[e]) * hw + p) * C;
        const T* f2 = pooled + ((b * s.N + jj[e]) * S + lv.offset + y1 * lv.w2 + x1) * C;
        for (int64_t c = 0; c < C; ++c) acc += to_float(f1[c]) * to_float(f2[c]);
      }
      v[k] = static_cast<float>(s.factor) * acc;
    }
    __syncthreads();
    if (valid && k < D * D) {
      const int64_t a = k / D, b = k % D, p = pix % hw, be = pix / hw;
      const float value = (1.0f - win.dx) * (1.0f - win.dy) * v[a * K + b] +
                          win.dx * (1.0f - win.dy) * v[(a + 1) * K + b] + (1.0f - win.dx) * win.dy * v[a * K + b + 1] +
                          win.dx * win.dy * v[(a + 1) * K + b + 1];
      out[((be * s.levels + l) * D * D + k) * hw + p] = from_float<T>(value);
    }
    __syncthreads();
  }
}

// Coordinate gradient: the same block layout; per-channel terms reduced by thread 0 in channel order.
template <typename T>
__global__ void __launch_bounds__(kMaxCornerThreads)
    alt_coords_backward_kernel(const T* __restrict__ fmap1, const T* __restrict__ pooled,
                               const float* __restrict__ coords, const int64_t* __restrict__ ii,
                               const int64_t* __restrict__ jj, const T* __restrict__ grad_out,
                               float* __restrict__ grad_coords, AltSizes s) {
  extern __shared__ float shared[];
  const int64_t hw = s.h * s.w, D = 2 * s.radius + 1, K = D + 1, KK = K * K, C = s.C;
  const int64_t k = threadIdx.x;
  const int64_t pix = blockIdx.x * static_cast<int64_t>(blockDim.y) + threadIdx.y;
  const bool valid = pix < s.B * s.E * hw;
  float* v = shared + threadIdx.y * 3 * KK;
  float* tx = v + KK;
  float* ty = tx + KK;
  const int64_t S = packed_pixels(s);
  float gx_total = 0.0f, gy_total = 0.0f;
  for (int64_t l = 0; l < s.levels; ++l) {
    const Level lv = level_of(s, l);
    Window<float> win;
    if (valid) {
      const int64_t b = pix / (s.E * hw), e = (pix / hw) % s.E, p = pix % hw;
      win = make_window<float>(coords[2 * pix] * lv.scale, coords[2 * pix + 1] * lv.scale, s.radius, lv.h2, lv.w2);
      const int64_t x1 = win.x0 + k / K, y1 = win.y0 + k % K;
      float acc = 0.0f;
      if (inside(x1, y1, lv.h2, lv.w2)) {
        const T* f1 = fmap1 + ((b * s.N + ii[e]) * hw + p) * C;
        const T* f2 = pooled + ((b * s.N + jj[e]) * S + lv.offset + y1 * lv.w2 + x1) * C;
        for (int64_t c = 0; c < C; ++c) acc += to_float(f1[c]) * to_float(f2[c]);
      }
      v[k] = static_cast<float>(s.factor) * acc;
    }
    __syncthreads();
    if (valid) {
      float sx = 0.0f, sy = 0.0f;
      if (k < D * D) {
        const int64_t a = k / D, b = k % D, p = pix % hw, be = pix / hw;
        const float t = to_float(grad_out[((be * s.levels + l) * D * D + k) * hw + p]);
        const float v00 = v[a * K + b], v10 = v[(a + 1) * K + b], v01 = v[a * K + b + 1], v11 = v[(a + 1) * K + b + 1];
        sx = t * ((1.0f - win.dy) * (v10 - v00) + win.dy * (v11 - v01));
        sy = t * ((1.0f - win.dx) * (v01 - v00) + win.dx * (v11 - v10));
      }
      tx[k] = sx;
      ty[k] = sy;
    }
    __syncthreads();
    if (valid && k == 0) {
      float sx = 0.0f, sy = 0.0f;
      for (int64_t q = 0; q < D * D; ++q) {
        sx += tx[q];
        sy += ty[q];
      }
      gx_total += sx * lv.scale;
      gy_total += sy * lv.scale;
    }
    __syncthreads();
  }
  if (valid && k == 0) {
    grad_coords[2 * pix] = gx_total;
    grad_coords[2 * pix + 1] = gy_total;
  }
}

// Map gradients: one block per (b, e, p); the corner weights in shared memory, channels over threads.
template <typename T>
__global__ void alt_maps_backward_kernel(const T* __restrict__ fmap1, const T* __restrict__ pooled,
                                         const float* __restrict__ coords, const int64_t* __restrict__ ii,
                                         const int64_t* __restrict__ jj, const T* __restrict__ grad_out,
                                         float* __restrict__ grad_fmap1, float* __restrict__ grad_pooled, AltSizes s) {
  extern __shared__ float shared[];
  const int64_t hw = s.h * s.w, D = 2 * s.radius + 1, K = D + 1, KK = K * K, C = s.C;
  float* g = shared;
  int64_t* corner = reinterpret_cast<int64_t*>(shared + ((KK + 1) & ~int64_t{1}));
  const int64_t pix = blockIdx.x;
  const int64_t b = pix / (s.E * hw), e = (pix / hw) % s.E, p = pix % hw, be = pix / hw;
  const int64_t S = packed_pixels(s);
  const T* f1 = fmap1 + ((b * s.N + ii[e]) * hw + p) * C;
  const T* f2 = pooled + (b * s.N + jj[e]) * S * C;
  float* g1 = grad_fmap1 != nullptr ? grad_fmap1 + ((b * s.N + ii[e]) * hw + p) * C : nullptr;
  float* g2 = grad_pooled != nullptr ? grad_pooled + (b * s.N + jj[e]) * S * C : nullptr;
  for (int64_t l = 0; l < s.levels; ++l) {
    const Level lv = level_of(s, l);
    const Window<float> win =
        make_window<float>(coords[2 * pix] * lv.scale, coords[2 * pix + 1] * lv.scale, s.radius, lv.h2, lv.w2);
    const T* go = grad_out + (be * s.levels + l) * D * D * hw + p;
    for (int64_t k = threadIdx.x; k < KK; k += blockDim.x) {
      const int64_t x1 = win.x0 + k / K, y1 = win.y0 + k % K;
      const bool in = inside(x1, y1, lv.h2, lv.w2);
      g[k] = in ? static_cast<float>(s.factor) * corner_grad<float>(go, hw, D, win.dx, win.dy, k / K, k % K) : 0.0f;
      corner[k] = in ? lv.offset + y1 * lv.w2 + x1 : -1;
    }
    __syncthreads();
    for (int64_t c = threadIdx.x; c < C; c += blockDim.x) {
      const float f1c = to_float(f1[c]);
      float acc = 0.0f;
      for (int64_t k = 0; k < KK; ++k) {
        if (corner[k] < 0) continue;
        acc += g[k] * to_float(f2[corner[k] * C + c]);
        if (g2 != nullptr) atomicAdd(g2 + corner[k] * C + c, g[k] * f1c);
      }
      if (g1 != nullptr) atomicAdd(g1 + c, acc);
    }
    __syncthreads();
  }
}

constexpr int kThreads = 256;

int64_t blocks_for(int64_t n, int64_t per_block) {
  return (n + per_block - 1) / per_block;
}

// gridDim.x takes at most 2³¹ − 1 blocks: a larger launch is refused instead of wrapping around in dim3.
bool grid_fits(int64_t blocks) {
  return blocks <= int64_t{2147483647};
}

template <typename T>
cudaError_t lookup_forward_typed(const void* volume, const float* coords, void* out, int64_t M, int64_t h, int64_t w,
                                 int64_t h2, int64_t w2, int64_t radius, float coord_scale, int64_t out_stride,
                                 cudaStream_t stream) {
  const int64_t n = M * h * w;
  if (n == 0) return cudaSuccess;
  if (!grid_fits(blocks_for(n, kThreads))) return cudaErrorInvalidConfiguration;
  lookup_forward_kernel<T><<<blocks_for(n, kThreads), kThreads, 0, stream>>>(
      static_cast<const T*>(volume), coords, static_cast<T*>(out), M, h, w, h2, w2, radius, coord_scale, out_stride);
  return cudaGetLastError();
}

template <typename T>
cudaError_t lookup_backward_typed(const void* volume, const float* coords, const void* grad_out, void* grad_volume,
                                  float* grad_coords, int64_t M, int64_t h, int64_t w, int64_t h2, int64_t w2,
                                  int64_t radius, float coord_scale, int64_t grad_out_stride, bool accumulate,
                                  cudaStream_t stream) {
  const int64_t n = M * h * w;
  if (n == 0) return cudaSuccess;
  if (!grid_fits(blocks_for(n, kThreads))) return cudaErrorInvalidConfiguration;
  lookup_backward_kernel<T><<<blocks_for(n, kThreads), kThreads, 0, stream>>>(
      static_cast<const T*>(volume), coords, static_cast<const T*>(grad_out), static_cast<T*>(grad_volume), grad_coords,
      M, h, w, h2, w2, radius, coord_scale, grad_out_stride, accumulate);
  return cudaGetLastError();
}

template <typename T>
cudaError_t alt_forward_typed(const void* fmap1, const void* pooled, const float* coords, const int64_t* ii,
                              const int64_t* jj, void* out, const AltSizes& s, cudaStream_t stream) {
  const int64_t KK = (2 * s.radius + 2) * (2 * s.radius + 2), n = s.B * s.E * s.h * s.w;
  if (n == 0) return cudaSuccess;
  const int64_t per_block = KK >= kThreads ? 1 : kThreads / KK;
  if (!grid_fits(blocks_for(n, per_block))) return cudaErrorInvalidConfiguration;
  const dim3 block(static_cast<unsigned>(KK), static_cast<unsigned>(per_block));
  alt_forward_kernel<T><<<blocks_for(n, per_block), block, per_block * KK * sizeof(float), stream>>>(
      static_cast<const T*>(fmap1), static_cast<const T*>(pooled), coords, ii, jj, static_cast<T*>(out), s);
  return cudaGetLastError();
}

template <typename T>
cudaError_t alt_backward_typed(const void* fmap1, const void* pooled, const float* coords, const int64_t* ii,
                               const int64_t* jj, const void* grad_out, float* grad_fmap1, float* grad_pooled,
                               float* grad_coords, const AltSizes& s, cudaStream_t stream) {
  const int64_t KK = (2 * s.radius + 2) * (2 * s.radius + 2), n = s.B * s.E * s.h * s.w;
  if (n == 0) return cudaSuccess;
  if (grad_coords != nullptr) {
    const int64_t per_block = KK >= kThreads ? 1 : kThreads / KK;
    if (!grid_fits(blocks_for(n, per_block))) return cudaErrorInvalidConfiguration;
    const dim3 block(static_cast<unsigned>(KK), static_cast<unsigned>(per_block));
    alt_coords_backward_kernel<T><<<blocks_for(n, per_block), block, 3 * per_block * KK * sizeof(float), stream>>>(
        static_cast<const T*>(fmap1), static_cast<const T*>(pooled), coords, ii, jj, static_cast<const T*>(grad_out),
        grad_coords, s);
    const cudaError_t status = cudaGetLastError();
    if (status != cudaSuccess) return status;
  }
  if (grad_fmap1 != nullptr || grad_pooled != nullptr) {
    if (!grid_fits(n)) return cudaErrorInvalidConfiguration;
    const size_t shared = ((KK + 1) & ~int64_t{1}) * sizeof(float) + KK * sizeof(int64_t);
    alt_maps_backward_kernel<T><<<n, 128, shared, stream>>>(static_cast<const T*>(fmap1), static_cast<const T*>(pooled),
                                                            coords, ii, jj, static_cast<const T*>(grad_out), grad_fmap1,
                                                            grad_pooled, s);
    return cudaGetLastError();
  }
  return cudaSuccess;
}

}  // namespace

#define FSLAM_CORR_DISPATCH(type, call) \
  switch (type) {                       \
    case CudaScalar::kFloat32: {        \
      using T = float;                  \
      return call;                      \
    }                                   \
    case CudaScalar::kFloat16: {        \
      using T = __half;                 \
      return call;                      \
    }                                   \
    case CudaScalar::kBFloat16: {       \
      using T = __nv_bfloat16;          \
      return call;                      \
    }                                   \
  }                                     \
  return cudaErrorInvalidValue

cudaError_t lookup_forward_cuda(CudaScalar type, const void* volume, const float* coords, void* out, int64_t M,
                                int64_t h, int64_t w, int64_t h2, int64_t w2, int64_t radius, float coord_scale,
                                int64_t out_stride, cudaStream_t stream) {
  if (radius < 0 || radius > kCudaMaxRadius) return cudaErrorInvalidValue;
  FSLAM_CORR_DISPATCH(
      type, lookup_forward_typed<T>(volume, coords, out, M, h, w, h2, w2, radius, coord_scale, out_stride, stream));
}

cudaError_t lookup_backward_cuda(CudaScalar type, const void* volume, const float* coords, const void* grad_out,
                                 void* grad_volume, float* grad_coords, int64_t M, int64_t h, int64_t w, int64_t h2,
                                 int64_t w2, int64_t radius, float coord_scale, int64_t grad_out_stride,
                                 bool accumulate, cudaStream_t stream) {
  if (radius < 0 || radius > kCudaMaxRadius) return cudaErrorInvalidValue;
  FSLAM_CORR_DISPATCH(type, lookup_backward_typed<T>(volume, coords, grad_out, grad_volume, grad_coords, M, h, w, h2,
                                                     w2, radius, coord_scale, grad_out_stride, accumulate, stream));
}

cudaError_t alt_forward_cuda(CudaScalar type, const void* fmap1, const void* pooled, const float* coords,
                             const int64_t* ii, const int64_t* jj, void* out, const AltSizes& sizes,
                             cudaStream_t stream) {
  if (sizes.radius < 0 || sizes.radius > kCudaMaxRadius || sizes.levels < 1) return cudaErrorInvalidValue;
  FSLAM_CORR_DISPATCH(type, alt_forward_typed<T>(fmap1, pooled, coords, ii, jj, out, sizes, stream));
}

cudaError_t alt_backward_cuda(CudaScalar type, const void* fmap1, const void* pooled, const float* coords,
                              const int64_t* ii, const int64_t* jj, const void* grad_out, float* grad_fmap1,
                              float* grad_pooled, float* grad_coords, const AltSizes& sizes, cudaStream_t stream) {
  if (sizes.radius < 0 || sizes.radius > kCudaMaxRadius || sizes.levels < 1) return cudaErrorInvalidValue;
  FSLAM_CORR_DISPATCH(type, alt_backward_typed<T>(fmap1, pooled, coords, ii, jj, grad_out, grad_fmap1, grad_pooled,
                                                  grad_coords, sizes, stream));
}

#undef FSLAM_CORR_DISPATCH

}  // namespace fslam::corr::kernels
