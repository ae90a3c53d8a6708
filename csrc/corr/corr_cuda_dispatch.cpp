// The CUDA half of the dispatch: unwraps CUDA tensors, converts coordinates to float32, runs the kernels of
// corr_cuda_kernels.cu on the current stream of the tensors' device, and converts the gradients back.
#include <ATen/ATen.h>

#include "corr_dispatch.h"
#include "fslam/util/check.h"

#if defined(FSLAM_CORR_WITH_CUDA)
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>

#include "corr_cuda_kernels.h"
#endif

namespace fslam::corr::detail {

#if defined(FSLAM_CORR_WITH_CUDA)

namespace {

kernels::CudaScalar cuda_scalar(at::ScalarType type, const char* op) {
  switch (type) {
    case at::kFloat:
      return kernels::CudaScalar::kFloat32;
    case at::kHalf:
      return kernels::CudaScalar::kFloat16;
    case at::kBFloat16:
      return kernels::CudaScalar::kBFloat16;
    default:
      throw Error(::fslam::detail::concat(op, ": CUDA kernels take float32, float16 or bfloat16, got ", type));
  }
}

void check_launch(cudaError_t status, const char* op) {
  FSLAM_CHECK(status == cudaSuccess, op, ": CUDA kernel launch failed: ", cudaGetErrorString(status));
}

void check_cuda_radius(int64_t radius, const char* op) {
  FSLAM_CHECK(radius <= kernels::kCudaMaxRadius, op, ": radius ", radius, " exceeds the CUDA kernels' maximum ",
              kernels::kCudaMaxRadius);
}

}  // namespace

bool cuda_kernels_compiled() {
  return true;
}

at::Tensor lookup_forward_cuda(const std::vector<at::Tensor>& levels, const at::Tensor& coords, int64_t radius) {
  const char* op = "corr_lookup";
  check_cuda_radius(radius, op);
  const at::Tensor& first = levels.front();
  const c10::cuda::CUDAGuard guard(first.device());
  const int64_t M = first.size(0), h = first.size(1), w = first.size(2), L = static_cast<int64_t>(levels.size());
  const int64_t DD = (2 * radius + 1) * (2 * radius + 1);
  const at::Tensor coords32 = coords.to(at::kFloat).contiguous();
  at::Tensor out = at::empty({M, L * DD, h, w}, first.options());
  const auto stream = c10::cuda::getCurrentCUDAStream(first.device().index()).stream();
  for (int64_t l = 0; l < L; ++l) {
    const at::Tensor& v = levels[l];
    check_launch(kernels::lookup_forward_cuda(
                     cuda_scalar(v.scalar_type(), op), v.data_ptr(), coords32.data_ptr<float>(),
                     static_cast<char*>(out.data_ptr()) + l * DD * h * w * out.element_size(), M, h, w, v.size(3),
                     v.size(4), radius, 1.0f / static_cast<float>(int64_t{1} << l), L * DD * h * w, stream),
                 op);
  }
  return out;
}

std::tuple<std::vector<at::Tensor>, at::Tensor> lookup_backward_cuda(const std::vector<at::Tensor>& levels,
                                                                     const at::Tensor& coords,
                                                                     const at::Tensor& grad_out, int64_t radius,
                                                                     const std::vector<bool>& need_levels,
                                                                     bool need_coords) {
  const char* op = "corr_lookup backward";
  check_cuda_radius(radius, op);
  const at::Tensor& first = levels.front();
  const c10::cuda::CUDAGuard guard(first.device());
  const int64_t M = first.size(0), h = first.size(1), w = first.size(2), L = static_cast<int64_t>(levels.size());
  const int64_t DD = (2 * radius + 1) * (2 * radius + 1);
  const at::Tensor coords32 = coords.to(at::kFloat).contiguous();
  std::vector<at::Tensor> grads(L);
  at::Tensor grad_coords32 = need_coords ? at::empty_like(coords32) : at::Tensor();
  const auto stream = c10::cuda::getCurrentCUDAStream(first.device().index()).stream();
  for (int64_t l = 0; l < L; ++l) {
    if (!need_levels[l] && !need_coords) continue;
    const at::Tensor& v = levels[l];
    if (need_levels[l]) grads[l] = at::zeros_like(v);
    check_launch(kernels::lookup_backward_cuda(
                     cuda_scalar(v.scalar_type(), op), v.data_ptr(), coords32.data_ptr<float>(),
                     static_cast<const char*>(grad_out.data_ptr()) + l * DD * h * w * grad_out.element_size(),
                     need_levels[l] ? grads[l].data_ptr() : nullptr,
                     need_coords ? grad_coords32.data_ptr<float>() : nullptr, M, h, w, v.size(3), v.size(4), radius,
                     1.0f / static_cast<float>(int64_t{1} << l), L * DD * h * w, /*accumulate=*/l > 0, stream),
                 op);
  }
  return {grads, need_coords ? grad_coords32.to(coords.scalar_type()) : at::Tensor()};
}

at::Tensor alt_forward_cuda(const at::Tensor& fmap1, const at::Tensor& pooled, const at::Tensor& coords,
                            const at::Tensor& ii, const at::Tensor& jj, const kernels::AltSizes& s) {
  const char* op = "alt_corr_lookup";
  check_cuda_radius(s.radius, op);
  const c10::cuda::CUDAGuard guard(fmap1.device());
  const int64_t D = 2 * s.radius + 1;
  const at::Tensor coords32 = coords.to(at::kFloat).contiguous();
  at::Tensor out = at::empty({s.B, s.E, s.levels * D * D, s.h, s.w}, fmap1.options());
  check_launch(
      kernels::alt_forward_cuda(cuda_scalar(fmap1.scalar_type(), op), fmap1.data_ptr(), pooled.data_ptr(),
                                coords32.data_ptr<float>(), ii.data_ptr<int64_t>(), jj.data_ptr<int64_t>(),
                                out.data_ptr(), s, c10::cuda::getCurrentCUDAStream(fmap1.device().index()).stream()),
      op);
  return out;
}

std::tuple<at::Tensor, at::Tensor, at::Tensor> alt_backward_cuda(const at::Tensor& fmap1, const at::Tensor& pooled,
                                                                 const at::Tensor& coords, const at::Tensor& ii,
                                                                 const at::Tensor& jj, const at::Tensor& grad_out,
                                                                 const kernels::AltSizes& s, bool need_fmap1,
                                                                 bool need_pooled, bool need_coords) {
  const char* op = "alt_corr_lookup backward";
  check_cuda_radius(s.radius, op);
  const c10::cuda::CUDAGuard guard(fmap1.device());
  const at::Tensor coords32 = coords.to(at::kFloat).contiguous();
  const auto f32 = fmap1.options().dtype(at::kFloat);
  at::Tensor g1 = need_fmap1 ? at::zeros(fmap1.sizes(), f32) : at::Tensor();
  at::Tensor g2 = need_pooled ? at::zeros(pooled.sizes(), f32) : at::Tensor();
  at::Tensor gc = need_coords ? at::empty_like(coords32) : at::Tensor();
  check_launch(kernels::alt_backward_cuda(cuda_scalar(fmap1.scalar_type(), op), fmap1.data_ptr(), pooled.data_ptr(),
                                          coords32.data_ptr<float>(), ii.data_ptr<int64_t>(), jj.data_ptr<int64_t>(),
                                          grad_out.data_ptr(), need_fmap1 ? g1.data_ptr<float>() : nullptr,
                                          need_pooled ? g2.data_ptr<float>() : nullptr,
                                          need_coords ? gc.data_ptr<float>() : nullptr, s,
                                          c10::cuda::getCurrentCUDAStream(fmap1.device().index()).stream()),
               op);
  return {need_fmap1 ? g1.to(fmap1.scalar_type()) : at::Tensor(),
          need_pooled ? g2.to(pooled.scalar_type()) : at::Tensor(),
          need_coords ? gc.to(coords.scalar_type()) : at::Tensor()};
}

#else  // no CUDA kernels in this build

bool cuda_kernels_compiled() {
  return false;
}

namespace {
[[noreturn]] void no_cuda(const char* op) {
  throw Error(::fslam::detail::concat(op,
                                      ": CUDA tensor given, but this build has no CUDA kernels "
                                      "(LibTorch without CUDA or no nvcc at configure time)"));
}
}  // namespace

at::Tensor lookup_forward_cuda(const std::vector<at::Tensor>&, const at::Tensor&, int64_t) {
  no_cuda("corr_lookup");
}
std::tuple<std::vector<at::Tensor>, at::Tensor> lookup_backward_cuda(const std::vector<at::Tensor>&, const at::Tensor&,
                                                                     const at::Tensor&, int64_t,
                                                                     const std::vector<bool>&, bool) {
  no_cuda("corr_lookup backward");
}
at::Tensor alt_forward_cuda(const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&,
                            const at::Tensor&, const kernels::AltSizes&) {
  no_cuda("alt_corr_lookup");
}
std::tuple<at::Tensor, at::Tensor, at::Tensor> alt_backward_cuda(const at::Tensor&, const at::Tensor&,
                                                                 const at::Tensor&, const at::Tensor&,
                                                                 const at::Tensor&, const at::Tensor&,
                                                                 const kernels::AltSizes&, bool, bool, bool) {
  no_cuda("alt_corr_lookup backward");
}

#endif

}  // namespace fslam::corr::detail
