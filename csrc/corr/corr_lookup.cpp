#include "fslam/corr/corr_lookup.h"

#include <ATen/ATen.h>
#include <torch/csrc/autograd/custom_function.h>

#include "corr_checks.h"
#include "corr_dispatch.h"

namespace fslam::corr {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

class CorrLookupFunction : public torch::autograd::Function<CorrLookupFunction> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& volume, const at::Tensor& coords,
                            int64_t radius) {
    const at::Tensor volume_c = volume.contiguous(), coords_c = coords.contiguous();
    ctx->save_for_backward({volume_c, coords_c});
    ctx->saved_data["radius"] = radius;
    return detail::lookup_forward(volume_c, coords_c, radius);
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const variable_list saved = ctx->get_saved_variables();
    const int64_t radius = ctx->saved_data["radius"].toInt();
    if (!grads[0].defined()) return {at::Tensor(), at::Tensor(), at::Tensor()};
    auto [grad_volume, grad_coords] =
        detail::lookup_backward(saved[0], saved[1], grads[0].contiguous(), radius, ctx->needs_input_grad(0),
                                ctx->needs_input_grad(1));
    return {grad_volume, grad_coords, at::Tensor()};
  }
};

}  // namespace

at::Tensor corr_lookup(const at::Tensor& volume, const at::Tensor& coords, int64_t radius) {
  const char* op = "corr_lookup";
  detail::check_radius(radius, op);
  detail::check_dim(volume, 5, op, "volume", "[M, h, w, h2, w2]");
  detail::check_dim(coords, 4, op, "coords", "[M, h, w, 2]");
  FSLAM_CHECK(coords.size(0) == volume.size(0) && coords.size(1) == volume.size(1) &&
                  coords.size(2) == volume.size(2) && coords.size(3) == 2,
              op, ": coords must be [M, h, w, 2] = [", volume.size(0), ", ", volume.size(1), ", ", volume.size(2),
              ", 2] for volume ", volume.sizes(), ", got ", coords.sizes());
  FSLAM_CHECK(volume.size(3) >= 1 && volume.size(4) >= 1, op, ": volume level is empty: ", volume.sizes());
  detail::check_floating(volume, op, "volume");
  detail::check_coords_dtype(volume, coords, op, "volume");
  detail::check_same_device(volume, coords, op, "volume", "coords");
  return CorrLookupFunction::apply(volume, coords, radius);
}

}  // namespace fslam::corr
