#include "fslam/net/feature_pca.h"

#include <ATen/ATen.h>

#include "fslam/device/host_read.h"
#include "fslam/util/check.h"

namespace fslam::net {

at::Tensor pca_rgb(const at::Tensor& features) {
  FSLAM_CHECK(features.dim() == 3 && features.size(0) >= 1 && features.size(1) >= 1 && features.size(2) >= 1,
              "pca_rgb: features must be [C, H, W] with C, H, W >= 1, got ", features.sizes());
  FSLAM_CHECK(at::isFloatingType(features.scalar_type()), "pca_rgb: features must be floating point, got ",
              features.scalar_type());
  const int64_t C = features.size(0), H = features.size(1), W = features.size(2);
  const at::Tensor x = device::read_to_host(features, at::kDouble).reshape({C, H * W});
  FSLAM_CHECK(at::isfinite(x).all().item<bool>(), "pca_rgb: features contain NaN or infinity");
  const at::Tensor centred = x - x.mean(1, /*keepdim=*/true);
  const at::Tensor covariance = at::matmul(centred, centred.t()) / static_cast<double>(H * W);
  auto [eigenvalues, eigenvectors] = at::linalg_eigh(covariance);  // ascending
  const int64_t k = std::min<int64_t>(3, C);
  at::Tensor components = eigenvectors.flip({1}).narrow(1, 0, k);  // [C, k], largest variance first
  const at::Tensor variances = eigenvalues.flip({0}).narrow(0, 0, k);
  const at::Tensor largest = components.abs().argmax(0);
  components = components * at::sign(components.gather(0, largest.unsqueeze(0)));
  const at::Tensor projected = at::matmul(components.t(), centred);  // [k, H·W]

  at::Tensor rgb = at::full({3, H * W}, 128.0, at::kDouble);
  const double scale = eigenvalues.abs().max().item<double>();
  const at::Tensor quantiles = at::tensor({0.01, 0.99}, at::kDouble);
  for (int64_t c = 0; c < k; ++c) {
    if (scale == 0.0 || variances[c].item<double>() <= 1e-12 * scale) continue;  // no variance: stays grey
    const at::Tensor p = projected[c];
    const at::Tensor q = at::quantile(p, quantiles);
    const double lo = q[0].item<double>(), hi = q[1].item<double>();
    if (hi <= lo) continue;
    rgb[c] = ((p - lo) * (255.0 / (hi - lo))).clamp(0.0, 255.0);
  }
  return at::round(rgb).to(at::kByte).reshape({3, H, W}).permute({1, 2, 0}).contiguous();
}

}  // namespace fslam::net
