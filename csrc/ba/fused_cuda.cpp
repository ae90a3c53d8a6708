#include "fused_cuda.h"

#include <ATen/ATen.h>
#include <ATen/Dispatch.h>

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

cudaStream_t stream_of(const at::Tensor& t) { return c10::cuda::getCurrentCUDAStream(t.device().index()).stream(); }

const fused::EdgeGeometry* geometry_pointer(const at::Tensor& geometry) {
  FSLAM_CHECK(geometry.is_cuda() && geometry.scalar_type() == at::kByte && geometry.is_contiguous(),
              "fused BA: the edge geometry must be contiguous bytes on the GPU");
  return reinterpret_cast<const fused::EdgeGeometry*>(geometry.data_ptr<uint8_t>());
}

}  // namespace

bool fused_cuda_compiled() { return true; }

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
  check_launch(
      kernels::linearize_geometry(geometry_pointer(geometry), constants, data, pixels, stream_of(geometry)),
      "BA linearisation (geometry rows)");
}

void edge_terms_cuda(const Linearization& lin, const PackedEdgeTerms& out) {
  FSLAM_CHECK(lin.residual.is_cuda(), "edge_terms_cuda needs a CUDA linearisation");
  const c10::cuda::CUDAGuard guard(lin.residual.device());
  const int64_t b = lin.residual.size(0), e = lin.residual.size(1), hw = lin.residual.size(2);
  const int64_t rows = lin.residual.size(3);
  const bool geometry = lin.jac_sample.defined();
  const at::Tensor r = lin.residual.contiguous(), w = lin.weight.contiguous();
  const at::Tensor ji = lin.jac_pose_i.contiguous(), jj = lin.jac_pose_j.contiguous();
  const at::Tensor jd = lin.jac_disp.contiguous();
  const at::Tensor js = geometry ? lin.jac_sample.contiguous() : at::Tensor();
  const cudaStream_t stream = stream_of(r);
  AT_DISPATCH_FLOATING_TYPES(r.scalar_type(), "ba_edge_terms_cuda", [&] {
    fused::PixelTermData<scalar_t> data{};
    data.residual = r.data_ptr<scalar_t>();
    data.weight = w.data_ptr<scalar_t>();
    data.jac_pose_i = ji.data_ptr<scalar_t>();
    data.jac_pose_j = jj.data_ptr<scalar_t>();
    data.jac_disp = jd.data_ptr<scalar_t>();
    data.e_blocks = out.e.data_ptr<double>();
    data.c = out.c.data_ptr<double>();
    data.w = out.w.data_ptr<double>();
    if (geometry) {
      data.jac_sample = js.data_ptr<scalar_t>();
      data.e_sample = out.e_sample.data_ptr<double>();
      data.c_sample = out.c_sample.data_ptr<double>();
      data.w_sample = out.w_sample.data_ptr<double>();
    }
    check_launch(kernels::hessian_blocks(data, b * e, hw, rows, out.h.data_ptr<double>(), out.v.data_ptr<double>(),
                                         stream),
                 "BA Hessian blocks");
    check_launch(kernels::pixel_terms(data, b * e, hw, rows, stream), "BA per-pixel terms");
  });
}

#else

bool fused_cuda_compiled() { return false; }

namespace {
[[noreturn]] void no_cuda() {
  throw Error("the fused BA implementation's CUDA kernels are not in this build (LibTorch without CUDA, or no nvcc)");
}
}  // namespace

template <typename T>
void linearize_flow_cuda(const at::Tensor&, const fused::PixelConstants&, const fused::LinearizationData<T>&,
                         int64_t) {
  no_cuda();
}
template <typename T>
void linearize_geometry_cuda(const at::Tensor&, const fused::PixelConstants&, const fused::LinearizationData<T>&,
                             int64_t) {
  no_cuda();
}
void edge_terms_cuda(const Linearization&, const PackedEdgeTerms&) { no_cuda(); }

#endif

template void linearize_flow_cuda<float>(const at::Tensor&, const fused::PixelConstants&,
                                         const fused::LinearizationData<float>&, int64_t);
template void linearize_flow_cuda<double>(const at::Tensor&, const fused::PixelConstants&,
                                          const fused::LinearizationData<double>&, int64_t);
template void linearize_geometry_cuda<float>(const at::Tensor&, const fused::PixelConstants&,
                                             const fused::LinearizationData<float>&, int64_t);
template void linearize_geometry_cuda<double>(const at::Tensor&, const fused::PixelConstants&,
                                              const fused::LinearizationData<double>&, int64_t);

}  // namespace fslam::ba
