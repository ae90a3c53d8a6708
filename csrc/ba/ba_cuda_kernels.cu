#include "ba_cuda_kernels.h"

namespace fslam::ba::kernels {
namespace {

constexpr int kThreads = 256;
constexpr int kWarps = kThreads / 32;

int64_t blocks_for(int64_t items) {
  return (items + kThreads - 1) / kThreads;
}

// One pass of the linearisation: the flow rows, or (kGeometryRows) the geometry rows. The projection is recomputed
// in the second pass rather than stored (cheaper than ~230 bytes per pixel of memory traffic on a GPU).
template <typename T, bool kGeometryRows>
__global__ void linearize_kernel(const fused::EdgeGeometry* __restrict__ geometry, fused::PixelConstants constants,
                                 fused::LinearizationData<T> data, int64_t pixels) {
  const int64_t idx = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (idx >= pixels) return;
  const fused::EdgeGeometry& g = geometry[idx / (constants.h * constants.w)];
  fused::FlowPixel f = fused::project_pixel_at(g, idx, constants, data);
  if (kGeometryRows) {
    fused::linearize_geometry_pixel(g, f, idx, constants, data, fused::rows_at(data, idx, constants.rows));
  } else {
    fused::linearize_flow_pixel(g, f, idx, constants, data, fused::rows_at(data, idx, constants.rows));
  }
}

template <typename T>
__global__ void pixel_terms_kernel(fused::PixelTermData<T> data, int64_t items, int64_t hw, int64_t rows) {
  const int64_t idx = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (idx >= items) return;
  fused::pixel_terms(idx / hw, idx % hw, hw, rows, data);
}

template <typename T>
__global__ void __launch_bounds__(kThreads)
    hessian_blocks_kernel(fused::PixelTermData<T> data, int64_t hw, int64_t rows, double* __restrict__ h_out,
                          double* __restrict__ v_out) {
  const int64_t edge = blockIdx.x;
  const int group = static_cast<int>(blockIdx.y);
  double acc[36];
#pragma unroll
  for (int k = 0; k < 36; ++k) acc[k] = 0.0;
  for (int64_t p = threadIdx.x; p < hw; p += kThreads)
    fused::accumulate_hessian_group(group, edge, p, hw, rows, data, acc);
  __shared__ double partial[kWarps][36];
  const int lane = threadIdx.x % 32, warp = threadIdx.x / 32;
#pragma unroll
  for (int k = 0; k < 36; ++k) {
    double value = acc[k];
    for (int offset = 16; offset > 0; offset /= 2) value += __shfl_down_sync(0xffffffffu, value, offset);
    if (lane == 0) partial[warp][k] = value;
  }
  __syncthreads();
  const int count = group == 3 ? 2 * fused::kDim : 36;
  if (threadIdx.x < count) {
    double sum = 0.0;
    for (int w = 0; w < kWarps; ++w) sum += partial[w][threadIdx.x];
    if (group < 3) {
      h_out[(edge * 3 + group) * 36 + threadIdx.x] = sum;
    } else {
      v_out[edge * 2 * fused::kDim + threadIdx.x] = sum;
    }
  }
}

}  // namespace

template <typename T>
cudaError_t linearize_flow(const fused::EdgeGeometry* geometry, const fused::PixelConstants& constants,
                           const fused::LinearizationData<T>& data, int64_t pixels, cudaStream_t stream) {
  if (pixels == 0) return cudaSuccess;
  linearize_kernel<T, false><<<blocks_for(pixels), kThreads, 0, stream>>>(geometry, constants, data, pixels);
  return cudaGetLastError();
}

template <typename T>
cudaError_t linearize_geometry(const fused::EdgeGeometry* geometry, const fused::PixelConstants& constants,
                               const fused::LinearizationData<T>& data, int64_t pixels, cudaStream_t stream) {
  if (pixels == 0) return cudaSuccess;
  linearize_kernel<T, true><<<blocks_for(pixels), kThreads, 0, stream>>>(geometry, constants, data, pixels);
  return cudaGetLastError();
}

template <typename T>
cudaError_t pixel_terms(const fused::PixelTermData<T>& data, int64_t edges, int64_t hw, int64_t rows,
                        cudaStream_t stream) {
  const int64_t items = edges * hw;
  if (items == 0) return cudaSuccess;
  pixel_terms_kernel<T><<<blocks_for(items), kThreads, 0, stream>>>(data, items, hw, rows);
  return cudaGetLastError();
}

template <typename T>
cudaError_t hessian_blocks(const fused::PixelTermData<T>& data, int64_t edges, int64_t hw, int64_t rows, double* h_out,
                           double* v_out, cudaStream_t stream) {
  if (edges == 0) return cudaSuccess;
  const dim3 grid(static_cast<unsigned>(edges), 4);
  hessian_blocks_kernel<T><<<grid, kThreads, 0, stream>>>(data, hw, rows, h_out, v_out);
  return cudaGetLastError();
}

#define FSLAM_BA_INSTANTIATE(T)                                                                                       \
  template cudaError_t linearize_flow<T>(const fused::EdgeGeometry*, const fused::PixelConstants&,                    \
                                         const fused::LinearizationData<T>&, int64_t, cudaStream_t);                  \
  template cudaError_t linearize_geometry<T>(const fused::EdgeGeometry*, const fused::PixelConstants&,                \
                                             const fused::LinearizationData<T>&, int64_t, cudaStream_t);              \
  template cudaError_t pixel_terms<T>(const fused::PixelTermData<T>&, int64_t, int64_t, int64_t, cudaStream_t);       \
  template cudaError_t hessian_blocks<T>(const fused::PixelTermData<T>&, int64_t, int64_t, int64_t, double*, double*, \
                                         cudaStream_t);
FSLAM_BA_INSTANTIATE(float)
FSLAM_BA_INSTANTIATE(double)
#undef FSLAM_BA_INSTANTIATE

}  // namespace fslam::ba::kernels
