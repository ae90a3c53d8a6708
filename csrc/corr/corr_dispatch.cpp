#include "corr_dispatch.h"

#include <ATen/ATen.h>

#include "corr_cpu_kernels.h"
#include "fslam/util/check.h"

namespace fslam::corr::detail {
namespace {

template <typename F>
auto dispatch_cpu(at::ScalarType type, const char* op, F&& f) {
  switch (type) {
    case at::kFloat:
      return f(float{});
    case at::kDouble:
      return f(double{});
    default:
      throw Error(::fslam::detail::concat(op, ": CPU kernels take float32 or float64, got ", type));
  }
}

}  // namespace

at::Tensor lookup_forward(const at::Tensor& volume, const at::Tensor& coords, int64_t radius) {
  if (volume.is_cuda()) return lookup_forward_cuda(volume, coords, radius);
  FSLAM_CHECK(volume.is_cpu(), "corr_lookup: unsupported device ", volume.device());
  const int64_t M = volume.size(0), h = volume.size(1), w = volume.size(2), h2 = volume.size(3), w2 = volume.size(4);
  const int64_t D = 2 * radius + 1;
  at::Tensor out = at::empty({M, D * D, h, w}, volume.options());
  dispatch_cpu(volume.scalar_type(), "corr_lookup", [&](auto tag) {
    using T = decltype(tag);
    kernels::lookup_forward_cpu<T>(volume.data_ptr<T>(), coords.data_ptr<T>(), out.data_ptr<T>(), M, h, w, h2, w2,
                                   radius);
    return 0;
  });
  return out;
}

std::tuple<at::Tensor, at::Tensor> lookup_backward(const at::Tensor& volume, const at::Tensor& coords,
                                                   const at::Tensor& grad_out, int64_t radius, bool need_volume,
                                                   bool need_coords) {
  if (volume.is_cuda()) return lookup_backward_cuda(volume, coords, grad_out, radius, need_volume, need_coords);
  FSLAM_CHECK(volume.is_cpu(), "corr_lookup: unsupported device ", volume.device());
  const int64_t M = volume.size(0), h = volume.size(1), w = volume.size(2), h2 = volume.size(3), w2 = volume.size(4);
  // The kernel writes every element of the volume gradient (zeros included): no separate memset pass.
  at::Tensor grad_volume = need_volume ? at::empty_like(volume) : at::Tensor();
  at::Tensor grad_coords = need_coords ? at::empty_like(coords) : at::Tensor();
  dispatch_cpu(volume.scalar_type(), "corr_lookup backward", [&](auto tag) {
    using T = decltype(tag);
    kernels::lookup_backward_cpu<T>(volume.data_ptr<T>(), coords.data_ptr<T>(), grad_out.data_ptr<T>(),
                                    need_volume ? grad_volume.data_ptr<T>() : nullptr,
                                    need_coords ? grad_coords.data_ptr<T>() : nullptr, M, h, w, h2, w2, radius);
    return 0;
  });
  return {grad_volume, grad_coords};
}

at::Tensor alt_forward(const at::Tensor& fmap1, const at::Tensor& pooled, const at::Tensor& coords,
                       const at::Tensor& ii, const at::Tensor& jj, const kernels::AltSizes& s) {
  if (fmap1.is_cuda()) return alt_forward_cuda(fmap1, pooled, coords, ii, jj, s);
  FSLAM_CHECK(fmap1.is_cpu(), "alt_corr_lookup: unsupported device ", fmap1.device());
  const int64_t D = 2 * s.radius + 1;
  at::Tensor out = at::empty({s.B, s.E, s.levels * D * D, s.h, s.w}, fmap1.options());
  dispatch_cpu(fmap1.scalar_type(), "alt_corr_lookup", [&](auto tag) {
    using T = decltype(tag);
    kernels::alt_forward_cpu<T>(fmap1.data_ptr<T>(), pooled.data_ptr<T>(), coords.data_ptr<T>(),
                                ii.data_ptr<int64_t>(), jj.data_ptr<int64_t>(), out.data_ptr<T>(), s);
    return 0;
  });
  return out;
}

std::tuple<at::Tensor, at::Tensor, at::Tensor> alt_backward(const at::Tensor& fmap1, const at::Tensor& pooled,
                                                            const at::Tensor& coords, const at::Tensor& ii,
                                                            const at::Tensor& jj, const at::Tensor& grad_out,
                                                            const kernels::AltSizes& s, bool need_fmap1,
                                                            bool need_pooled, bool need_coords) {
  if (fmap1.is_cuda()) {
    return alt_backward_cuda(fmap1, pooled, coords, ii, jj, grad_out, s, need_fmap1, need_pooled, need_coords);
  }
  FSLAM_CHECK(fmap1.is_cpu(), "alt_corr_lookup: unsupported device ", fmap1.device());
  at::Tensor g1 = need_fmap1 ? at::empty_like(fmap1) : at::Tensor();
  at::Tensor g2 = need_pooled ? at::empty_like(pooled) : at::Tensor();
  at::Tensor gc = need_coords ? at::empty_like(coords) : at::Tensor();
  dispatch_cpu(fmap1.scalar_type(), "alt_corr_lookup backward", [&](auto tag) {
    using T = decltype(tag);
    kernels::alt_backward_cpu<T>(fmap1.data_ptr<T>(), pooled.data_ptr<T>(), coords.data_ptr<T>(),
                                 ii.data_ptr<int64_t>(), jj.data_ptr<int64_t>(), grad_out.data_ptr<T>(),
                                 need_fmap1 ? g1.data_ptr<T>() : nullptr, need_pooled ? g2.data_ptr<T>() : nullptr,
                                 need_coords ? gc.data_ptr<T>() : nullptr, s);
    return 0;
  });
  return {g1, g2, gc};
}

}  // namespace fslam::corr::detail
