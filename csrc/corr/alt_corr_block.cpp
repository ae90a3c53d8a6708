#include "fslam/corr/alt_corr_block.h"

#include <ATen/ATen.h>
#include <torch/csrc/autograd/custom_function.h>

#include <vector>

#include "corr_checks.h"
#include "corr_dispatch.h"

namespace fslam::corr {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

int64_t packed_pixels(int64_t h, int64_t w, int64_t levels) {
  int64_t S = 0;
  for (int64_t l = 0; l < levels; ++l) S += (h >> l) * (w >> l);
  return S;
}

class AltCorrFunction : public torch::autograd::Function<AltCorrFunction> {
 public:
  // fmap1 [B, N, C, h, w], pooled [B, N, S, C], coords [B, E, h, w, 2], ii/jj [E] on the maps' device.
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& fmap1, const at::Tensor& pooled,
                            const at::Tensor& coords, const at::Tensor& ii, const at::Tensor& jj, int64_t levels,
                            int64_t radius, double factor) {
    const at::Tensor fmap1_cl = fmap1.permute({0, 1, 3, 4, 2}).contiguous();  // free when already channels-last
    const at::Tensor pooled_c = pooled.contiguous(), coords_c = coords.contiguous();
    const at::Tensor ii_c = ii.contiguous(), jj_c = jj.contiguous();
    ctx->save_for_backward({fmap1_cl, pooled_c, coords_c, ii_c, jj_c});
    ctx->saved_data["levels"] = levels;
    ctx->saved_data["radius"] = radius;
    ctx->saved_data["factor"] = factor;
    return detail::alt_forward(fmap1_cl, pooled_c, coords_c, ii_c, jj_c,
                               sizes(fmap1_cl, coords_c, levels, radius, factor));
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const variable_list saved = ctx->get_saved_variables();
    if (!grads[0].defined()) return variable_list(8);
    const kernels::AltSizes s = sizes(saved[0], saved[2], ctx->saved_data["levels"].toInt(),
                                      ctx->saved_data["radius"].toInt(), ctx->saved_data["factor"].toDouble());
    auto [g1, g2, gc] =
        detail::alt_backward(saved[0], saved[1], saved[2], saved[3], saved[4], grads[0].contiguous(), s,
                             ctx->needs_input_grad(0), ctx->needs_input_grad(1), ctx->needs_input_grad(2));
    // grad_fmap1 is channels-last [B, N, h, w, C]: hand it back in fmap1's shape [B, N, C, h, w].
    return {g1.defined() ? g1.permute({0, 1, 4, 2, 3}) : g1,
            g2,
            gc,
            at::Tensor(),
            at::Tensor(),
            at::Tensor(),
            at::Tensor(),
            at::Tensor()};
  }

 private:
  static kernels::AltSizes sizes(const at::Tensor& fmap1_cl, const at::Tensor& coords, int64_t levels, int64_t radius,
                                 double factor) {
    return {fmap1_cl.size(0), fmap1_cl.size(1), coords.size(1), fmap1_cl.size(4), fmap1_cl.size(2), fmap1_cl.size(3),
            levels,           radius,           factor};
  }
};

}  // namespace

at::Tensor pack_pyramid(const at::Tensor& fmaps, int64_t levels) {
  const char* op = "pack_pyramid";
  detail::check_dim(fmaps, 5, op, "fmaps", "[B, N, C, h, w]");
  detail::check_floating(fmaps, op, "fmaps");
  const int64_t B = fmaps.size(0), N = fmaps.size(1), C = fmaps.size(2), h = fmaps.size(3), w = fmaps.size(4);
  FSLAM_CHECK(levels >= 1 && (h >> (levels - 1)) >= 1 && (w >> (levels - 1)) >= 1, op, ": maps of ", h, "x", w,
              " cannot make ", levels, " levels");
  std::vector<at::Tensor> parts;
  at::Tensor level = fmaps.reshape({B * N, C, h, w});
  for (int64_t l = 0; l < levels; ++l) {
    if (l > 0) level = at::avg_pool2d(level, {2, 2}, {2, 2});
    parts.push_back(level.reshape({B, N, C, level.size(2) * level.size(3)}));
  }
  return at::cat(parts, 3).permute({0, 1, 3, 2}).contiguous();
}

at::Tensor alt_corr_lookup(const at::Tensor& fmap1, const at::Tensor& pooled, const at::Tensor& coords,
                           const at::Tensor& ii, const at::Tensor& jj, const CorrOptions& options) {
  const char* op = "alt_corr_lookup";
  detail::check_radius(options.radius, op);
  options.check();
  detail::check_dim(fmap1, 5, op, "fmap1", "[B, N, C, h, w]");
  detail::check_dim(pooled, 4, op, "pooled", "[B, N, S, C]");
  detail::check_dim(coords, 5, op, "coords", "[B, E, h, w, 2]");
  detail::check_floating(fmap1, op, "fmap1");
  const int64_t B = fmap1.size(0), N = fmap1.size(1), C = fmap1.size(2), h = fmap1.size(3), w = fmap1.size(4);
  FSLAM_CHECK((h >> (options.levels - 1)) >= 1 && (w >> (options.levels - 1)) >= 1, op, ": maps of ", h, "x", w,
              " are too small for ", options.levels, " levels");
  const int64_t S = packed_pixels(h, w, options.levels);
  FSLAM_CHECK(pooled.size(0) == B && pooled.size(1) == N && pooled.size(2) == S && pooled.size(3) == C, op,
              ": pooled must be [", B, ", ", N, ", ", S, ", ", C, "] (pack_pyramid of ", options.levels,
              " levels), got ", pooled.sizes());
  FSLAM_CHECK(pooled.scalar_type() == fmap1.scalar_type(), op, ": pooled is ", pooled.scalar_type(), " but fmap1 is ",
              fmap1.scalar_type());
  detail::check_edges(ii, jj, N, op);
  const int64_t E = ii.size(0);
  FSLAM_CHECK(
      coords.size(0) == B && coords.size(1) == E && coords.size(2) == h && coords.size(3) == w && coords.size(4) == 2,
      op, ": coords must be [", B, ", ", E, ", ", h, ", ", w, ", 2], got ", coords.sizes());
  detail::check_coords_dtype(fmap1, coords, op, "fmap1");
  detail::check_same_device(fmap1, pooled, op, "fmap1", "pooled");
  detail::check_same_device(fmap1, coords, op, "fmap1", "coords");
  return AltCorrFunction::apply(fmap1, pooled, coords, ii.to(fmap1.device()), jj.to(fmap1.device()), options.levels,
                                options.radius, options.factor(C));
}

AltCorrBlock::AltCorrBlock(const at::Tensor& fmaps, CorrOptions options) : options_(options) {
  options_.check();
  detail::check_dim(fmaps, 5, "AltCorrBlock", "fmaps", "[B, N, C, h, w]");
  // The first map channels-last once (a view of it is handed to the op, so the op's own conversion is free).
  fmaps_ = fmaps.permute({0, 1, 3, 4, 2}).contiguous().permute({0, 1, 4, 2, 3});
  pooled_ = pack_pyramid(fmaps, options_.levels);
}

at::Tensor AltCorrBlock::operator()(const at::Tensor& coords, const at::Tensor& ii, const at::Tensor& jj) const {
  return alt_corr_lookup(fmaps_, pooled_, coords, ii, jj, options_);
}

}  // namespace fslam::corr
