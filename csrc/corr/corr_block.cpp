#include "fslam/corr/corr_block.h"

#include <ATen/ATen.h>

#include "corr_checks.h"
#include "fslam/corr/corr_lookup.h"

namespace fslam::corr {

at::Tensor all_pairs_correlation(const at::Tensor& fmap1, const at::Tensor& fmap2, double factor) {
  const char* op = "all_pairs_correlation";
  detail::check_dim(fmap1, 4, op, "fmap1", "[M, C, h, w]");
  detail::check_dim(fmap2, 4, op, "fmap2", "[M, C, h, w]");
  FSLAM_CHECK(fmap1.sizes() == fmap2.sizes(), op, ": fmap1 ", fmap1.sizes(), " and fmap2 ", fmap2.sizes(), " differ");
  detail::check_floating(fmap1, op, "fmap1");
  FSLAM_CHECK(fmap1.scalar_type() == fmap2.scalar_type(), op, ": fmap1 is ", fmap1.scalar_type(), " but fmap2 is ",
              fmap2.scalar_type());
  detail::check_same_device(fmap1, fmap2, op, "fmap1", "fmap2");
  const int64_t M = fmap1.size(0), C = fmap1.size(1), h = fmap1.size(2), w = fmap1.size(3);
  // Scale the small operand, not the (h·w)² product.
  const at::Tensor a = (fmap1 * factor).reshape({M, C, h * w});
  const at::Tensor b = fmap2.reshape({M, C, h * w});
  return at::matmul(a.transpose(1, 2), b).view({M, h, w, h, w});
}

CorrBlock::CorrBlock(const at::Tensor& fmaps, const at::Tensor& ii, const at::Tensor& jj, CorrOptions options)
    : options_(options) {
  const char* op = "CorrBlock";
  options_.check();
  detail::check_dim(fmaps, 5, op, "fmaps", "[B, N, C, h, w]");
  detail::check_floating(fmaps, op, "fmaps");
  detail::check_edges(ii, jj, fmaps.size(1), op);
  batch_ = fmaps.size(0);
  edges_ = ii.size(0);
  height_ = fmaps.size(3);
  width_ = fmaps.size(4);
  FSLAM_CHECK((height_ >> (options_.levels - 1)) >= 1 && (width_ >> (options_.levels - 1)) >= 1, op, ": maps of ",
              height_, "x", width_, " are too small for ", options_.levels, " levels");
  const int64_t C = fmaps.size(2);
  const at::Tensor ii_d = ii.to(fmaps.device()), jj_d = jj.to(fmaps.device());
  const at::Tensor f1 = fmaps.index_select(1, ii_d).flatten(0, 1);
  const at::Tensor f2 = fmaps.index_select(1, jj_d).flatten(0, 1);
  at::Tensor level = all_pairs_correlation(f1, f2, options_.factor(C));
  const int64_t M = batch_ * edges_;
  pyramid_.push_back(level);
  for (int64_t l = 1; l < options_.levels; ++l) {
    const int64_t h2 = level.size(3), w2 = level.size(4);
    level = at::avg_pool2d(level.reshape({M * height_ * width_, 1, h2, w2}), {2, 2}, {2, 2});
    level = level.view({M, height_, width_, level.size(2), level.size(3)});
    pyramid_.push_back(level);
  }
}

at::Tensor CorrBlock::operator()(const at::Tensor& coords) const {
  const char* op = "CorrBlock";
  detail::check_dim(coords, 5, op, "coords", "[B, E, h, w, 2]");
  FSLAM_CHECK(coords.size(0) == batch_ && coords.size(1) == edges_ && coords.size(2) == height_ &&
                  coords.size(3) == width_ && coords.size(4) == 2,
              op, ": coords must be [", batch_, ", ", edges_, ", ", height_, ", ", width_, ", 2], got ",
              coords.sizes());
  const at::Tensor flat = coords.reshape({batch_ * edges_, height_, width_, 2});
  return corr_lookup_pyramid(pyramid_, flat, options_.radius)
      .view({batch_, edges_, options_.channels(), height_, width_});
}

}  // namespace fslam::corr
