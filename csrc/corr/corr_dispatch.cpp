#include "corr_dispatch.h"

#include <ATen/ATen.h>

#include <cstdint>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "corr_cpu_kernels.h"
#include "fslam/util/check.h"

namespace fslam::corr::detail {
namespace {

// The kernels' large dense results (the volume gradient above all: B·E·(hw)² values, mostly zeros, written once)
// land on fresh pages. Ask Linux for transparent huge pages on them: 512x fewer page faults on the first write. A
// hint only; ignored where unsupported or when THP is off.
void advise_huge_pages(const at::Tensor& t) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  if (t.nbytes() < 4 * kHuge) return;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(t.data_ptr()), end = begin + t.nbytes();
  const uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1), last = end & ~(kHuge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)t;
#endif
}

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

at::Tensor lookup_forward(const std::vector<at::Tensor>& levels, const at::Tensor& coords, int64_t radius) {
  const at::Tensor& first = levels.front();
  if (first.is_cuda()) return lookup_forward_cuda(levels, coords, radius);
  FSLAM_CHECK(first.is_cpu(), "corr_lookup: unsupported device ", first.device());
  const int64_t M = first.size(0), h = first.size(1), w = first.size(2), L = static_cast<int64_t>(levels.size());
  const int64_t DD = (2 * radius + 1) * (2 * radius + 1);
  at::Tensor out = at::empty({M, L * DD, h, w}, first.options());
  advise_huge_pages(out);
  dispatch_cpu(first.scalar_type(), "corr_lookup", [&](auto tag) {
    using T = decltype(tag);
    for (int64_t l = 0; l < L; ++l) {
      const at::Tensor& v = levels[l];
      kernels::lookup_forward_cpu<T>(v.data_ptr<T>(), coords.data_ptr<T>(), out.data_ptr<T>() + l * DD * h * w, M, h, w,
                                     v.size(3), v.size(4), radius, T(1) / static_cast<T>(int64_t{1} << l),
                                     L * DD * h * w);
    }
    return 0;
  });
  return out;
}

std::tuple<std::vector<at::Tensor>, at::Tensor> lookup_backward(const std::vector<at::Tensor>& levels,
                                                                const at::Tensor& coords, const at::Tensor& grad_out,
                                                                int64_t radius, const std::vector<bool>& need_levels,
                                                                bool need_coords) {
  const at::Tensor& first = levels.front();
  if (first.is_cuda()) return lookup_backward_cuda(levels, coords, grad_out, radius, need_levels, need_coords);
  FSLAM_CHECK(first.is_cpu(), "corr_lookup: unsupported device ", first.device());
  const int64_t M = first.size(0), h = first.size(1), w = first.size(2), L = static_cast<int64_t>(levels.size());
  const int64_t DD = (2 * radius + 1) * (2 * radius + 1);
  std::vector<at::Tensor> grads(L);
  // The kernel writes every element of a level's gradient (zeros included): no separate memset pass.
  for (int64_t l = 0; l < L; ++l) {
    if (need_levels[l]) {
      grads[l] = at::empty_like(levels[l]);
      advise_huge_pages(grads[l]);
    }
  }
  at::Tensor grad_coords = need_coords ? at::empty_like(coords) : at::Tensor();
  dispatch_cpu(first.scalar_type(), "corr_lookup backward", [&](auto tag) {
    using T = decltype(tag);
    for (int64_t l = 0; l < L; ++l) {
      if (!need_levels[l] && !need_coords) continue;
      const at::Tensor& v = levels[l];
      kernels::lookup_backward_cpu<T>(v.data_ptr<T>(), coords.data_ptr<T>(), grad_out.data_ptr<T>() + l * DD * h * w,
                                      need_levels[l] ? grads[l].data_ptr<T>() : nullptr,
                                      need_coords ? grad_coords.data_ptr<T>() : nullptr, M, h, w, v.size(3), v.size(4),
                                      radius, T(1) / static_cast<T>(int64_t{1} << l), L * DD * h * w,
                                      /*accumulate=*/l > 0);
    }
    return 0;
  });
  return {grads, grad_coords};
}

at::Tensor alt_forward(const at::Tensor& fmap1, const at::Tensor& pooled, const at::Tensor& coords,
                       const at::Tensor& ii, const at::Tensor& jj, const kernels::AltSizes& s) {
  if (fmap1.is_cuda()) return alt_forward_cuda(fmap1, pooled, coords, ii, jj, s);
  FSLAM_CHECK(fmap1.is_cpu(), "alt_corr_lookup: unsupported device ", fmap1.device());
  const int64_t D = 2 * s.radius + 1;
  at::Tensor out = at::empty({s.B, s.E, s.levels * D * D, s.h, s.w}, fmap1.options());
  advise_huge_pages(out);
  dispatch_cpu(fmap1.scalar_type(), "alt_corr_lookup", [&](auto tag) {
    using T = decltype(tag);
    kernels::alt_forward_cpu<T>(fmap1.data_ptr<T>(), pooled.data_ptr<T>(), coords.data_ptr<T>(), ii.data_ptr<int64_t>(),
                                jj.data_ptr<int64_t>(), out.data_ptr<T>(), s);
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
