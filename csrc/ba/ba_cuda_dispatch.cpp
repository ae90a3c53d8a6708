// The CUDA half of the dispatch (ba_dispatch.h): runs the kernels of ba_cuda_kernels.cu on CUDA pointers, on the
// current stream of the tensors' device.
#include <ATen/ATen.h>

#include "ba_dispatch.h"
#include "fslam/util/check.h"

#if defined(FSLAM_BA_WITH_CUDA)
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>

#include "ba_cuda_kernels.h"
#endif

namespace fslam::ba {

#if defined(FSLAM_BA_WITH_CUDA)

namespace {

void check_launch(cudaError_t status, const char* op) {
  FSLAM_CHECK(status == cudaSuccess, op, ": CUDA kernel launch failed: ", cudaGetErrorString(status));
}

cudaStream_t stream_of(const at::Tensor& t) {
  return c10::cuda::getCurrentCUDAStream(t.device().index()).stream();
}

const fused::EdgeGeometry* geometry_pointer(const at::Tensor& geometry) {
  FSLAM_CHECK(geometry.is_cuda() && geometry.scalar_type() == at::kByte && geometry.is_contiguous(),
              "fused BA: the edge geometry must be contiguous bytes on the GPU");
  return reinterpret_cast<const fused::EdgeGeometry*>(geometry.data_ptr<uint8_t>());
}

}  // namespace

bool fused_cuda_compiled() {
  return true;
}

template <typename T>
void linearize_flow_cuda(const at::Tensor& geometry, const fused::PixelConstants& constants,
                         const fused::LinearizationData<T>& data, int64_t pixels) {
  const c10::cuda::CUDAGuard guard(geometry.device());
  check_launch(kernels::linearize_flow(geometry_pointer(geometry), constants, data, pixels, stream_of(geometry)),
               "BA linearisation (flow rows)");
}

template <typename T>
void linearize_geometry_cuda(const at::Tensor& geometry, const fused::PixelConstants& constants,
                             const fused::LinearizationData<T>& data, int64_t pixels) {
  const c10::cuda::CUDAGuard guard(geometry.device());
  check_launch(kernels::linearize_geometry(geometry_pointer(geometry), constants, data, pixels, stream_of(geometry)),
               "BA linearisation (geometry rows)");
}

template <typename T>
void edge_terms_cuda(const at::Tensor& like, const fused::PixelTermData<T>& data, int64_t edges, int64_t hw,
                     int64_t rows, double* h_out, double* v_out) {
  FSLAM_CHECK(like.is_cuda(), "edge_terms_cuda needs CUDA tensors");
  const c10::cuda::CUDAGuard guard(like.device());
  const cudaStream_t stream = stream_of(like);
  check_launch(kernels::hessian_blocks(data, edges, hw, rows, h_out, v_out, stream), "BA Hessian blocks");
  check_launch(kernels::pixel_terms(data, edges, hw, rows, stream), "BA per-pixel terms");
}

#else

bool fused_cuda_compiled() {
  return false;
}

namespace {
[[noreturn]] void no_cuda() {
  throw Error("the fused BA implementation's CUDA kernels are not in this build (LibTorch without CUDA, or no nvcc)");
}
}  // namespace

template <typename T>
void linearize_flow_cuda(const at::Tensor&, const fused::PixelConstants&, const fused::LinearizationData<T>&, int64_t) {
  no_cuda();
}
template <typename T>
void linearize_geometry_cuda(const at::Tensor&, const fused::PixelConstants&, const fused::LinearizationData<T>&,
                             int64_t) {
  no_cuda();
}
template <typename T>
void edge_terms_cuda(const at::Tensor&, const fused::PixelTermData<T>&, int64_t, int64_t, int64_t, double*, double*) {
  no_cuda();
}

#endif

template void linearize_flow_cuda<float>(const at::Tensor&, const fused::PixelConstants&,
                                         const fused::LinearizationData<float>&, int64_t);
template void linearize_flow_cuda<double>(const at::Tensor&, const fused::PixelConstants&,
                                          const fused::LinearizationData<double>&, int64_t);
template void linearize_geometry_cuda<float>(const at::Tensor&, const fused::PixelConstants&,
                                             const fused::LinearizationData<float>&, int64_t);
template void linearize_geometry_cuda<double>(const at::Tensor&, const fused::PixelConstants&,
                                              const fused::LinearizationData<double>&, int64_t);
template void edge_terms_cuda<float>(const at::Tensor&, const fused::PixelTermData<float>&, int64_t, int64_t, int64_t,
                                     double*, double*);
template void edge_terms_cuda<double>(const at::Tensor&, const fused::PixelTermData<double>&, int64_t, int64_t, int64_t,
                                      double*, double*);

}  // namespace fslam::ba
