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
  static at::Tensor forward(AutogradContext* ctx, at::TensorList levels, const at::Tensor& coords, int64_t radius) {
    std::vector<at::Tensor> levels_c;
    for (const at::Tensor& level : levels) levels_c.push_back(level.contiguous());
    const at::Tensor coords_c = coords.contiguous();
    std::vector<at::Tensor> saved = levels_c;
    saved.push_back(coords_c);
    ctx->save_for_backward(saved);
    ctx->saved_data["radius"] = radius;
    return detail::lookup_forward(levels_c, coords_c, radius);
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    variable_list saved = ctx->get_saved_variables();
    const at::Tensor coords = saved.back();
    saved.pop_back();
    const size_t L = saved.size();
    variable_list result(L + 2);  // levels..., coords, radius
    if (!grads[0].defined()) return result;
    std::vector<bool> need_levels(L);
    for (size_t l = 0; l < L; ++l) need_levels[l] = ctx->needs_input_grad(l);
    auto [level_grads, grad_coords] = detail::lookup_backward(
        saved, coords, grads[0].contiguous(), ctx->saved_data["radius"].toInt(), need_levels, ctx->needs_input_grad(L));
    for (size_t l = 0; l < L; ++l) result[l] = level_grads[l];
    result[L] = grad_coords;
    return result;
  }
};

}  // namespace

at::Tensor corr_lookup_pyramid(const std::vector<at::Tensor>& levels, const at::Tensor& coords, int64_t radius) {
  const char* op = "corr_lookup";
  detail::check_radius(radius, op);
  FSLAM_CHECK(!levels.empty(), op, ": no volume levels given");
  detail::check_dim(coords, 4, op, "coords", "[M, h, w, 2]");
  for (size_t l = 0; l < levels.size(); ++l) {
    const at::Tensor& volume = levels[l];
    detail::check_dim(volume, 5, op, "volume", "[M, h, w, h2, w2]");
    FSLAM_CHECK(coords.size(0) == volume.size(0) && coords.size(1) == volume.size(1) &&
                    coords.size(2) == volume.size(2) && coords.size(3) == 2,
                op, ": coords must be [M, h, w, 2] = [", volume.size(0), ", ", volume.size(1), ", ", volume.size(2),
                ", 2] for volume level ", l, " of shape ", volume.sizes(), ", got ", coords.sizes());
    FSLAM_CHECK(volume.size(3) >= 1 && volume.size(4) >= 1, op, ": volume level ", l, " is empty: ", volume.sizes());
    detail::check_floating(volume, op, "volume");
    FSLAM_CHECK(volume.scalar_type() == levels[0].scalar_type(), op, ": volume level ", l, " is ", volume.scalar_type(),
                " but level 0 is ", levels[0].scalar_type());
    detail::check_same_device(volume, coords, op, "volume", "coords");
  }
  detail::check_coords_dtype(levels[0], coords, op, "volume");
  return CorrLookupFunction::apply(at::TensorList(levels), coords, radius);
}

at::Tensor corr_lookup(const at::Tensor& volume, const at::Tensor& coords, int64_t radius) {
  return corr_lookup_pyramid({volume}, coords, radius);
}

}  // namespace fslam::corr
