#include "fslam/slam/robust_reweighting.h"

#include <ATen/ATen.h>

#include <limits>

#include "fslam/util/check.h"

namespace fslam::slam {

at::Tensor cauchy_reweighted(const at::Tensor& weight, const at::Tensor& target, const at::Tensor& coords,
                             double floor) {
  FSLAM_CHECK(floor > 0, "robust reweighting: the scale floor must be > 0 grid px, got ", floor);
  FSLAM_CHECK(
      weight.dim() == 5 && weight.size(-1) == 2 && target.sizes() == weight.sizes() && coords.sizes() == weight.sizes(),
      "robust reweighting: weight, target and coords must be one [B, E, h, w, 2] shape, got ", weight.sizes(), ", ",
      target.sizes(), ", ", coords.sizes());
  const at::Tensor residual = (target - coords).norm(2, -1);  // [B, E, h, w]
  const at::Tensor measured = at::isfinite(residual) & (weight.select(-1, 0) > 0);
  const at::Tensor nan = at::full({}, std::numeric_limits<float>::quiet_NaN(), residual.options());
  const at::Tensor median = std::get<0>(at::where(measured, residual, nan).flatten(2).nanmedian(-1));  // [B, E]
  constexpr double kCauchyEfficiency = 2.385, kRayleighMedian = 1.1774;
  const at::Tensor scale =
      at::where(at::isfinite(median), median * (kCauchyEfficiency / kRayleighMedian), at::zeros_like(median))
          .clamp_min(floor)
          .view({median.size(0), median.size(1), 1, 1});
  const at::Tensor factor =
      at::where(at::isfinite(residual), (residual / scale).square().add(1).reciprocal(), at::ones_like(residual));
  return weight * factor.unsqueeze(-1).to(weight.scalar_type());
}

}  // namespace fslam::slam
