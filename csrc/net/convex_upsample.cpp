#include "fslam/net/convex_upsample.h"

#include <ATen/ATen.h>

#include "fslam/util/check.h"

namespace fslam::net {

at::Tensor convex_upsample(const at::Tensor& data, const at::Tensor& mask) {
  FSLAM_CHECK(data.dim() == 4, "convex_upsample: data must be [M, C, h, w], got ", data.sizes());
  const int64_t m = data.size(0), c = data.size(1), h = data.size(2), w = data.size(3);
  FSLAM_CHECK(mask.dim() == 4 && mask.size(0) == m && mask.size(1) == 9 * 64 && mask.size(2) == h && mask.size(3) == w,
              "convex_upsample: mask must be [", m, ", 576, ", h, ", ", w, "], got ", mask.sizes());
  const at::Tensor weights = at::softmax(mask.view({m, 1, 9, 8, 8, h, w}), 2);
  const at::Tensor neighbours = at::im2col(data, {3, 3}, {1, 1}, {1, 1}, {1, 1}).view({m, c, 9, 1, 1, h, w});
  const at::Tensor combined = (weights * neighbours).sum(2);  // [m, c, 8, 8, h, w]
  return combined.permute({0, 1, 4, 2, 5, 3}).reshape({m, c, 8 * h, 8 * w});
}

at::Tensor upsample_disparity(const at::Tensor& disps, const at::Tensor& mask) {
  FSLAM_CHECK(disps.dim() == 4, "upsample_disparity: disps must be [B, N, h, w], got ", disps.sizes());
  FSLAM_CHECK(mask.dim() == 5 && mask.size(0) == disps.size(0) && mask.size(1) == disps.size(1),
              "upsample_disparity: mask must be [B, N, 576, h, w], got ", mask.sizes());
  const at::Tensor up = convex_upsample(disps.flatten(0, 1).unsqueeze(1), mask.flatten(0, 1));
  return up.squeeze(1).unflatten(0, {disps.size(0), disps.size(1)});
}

}  // namespace fslam::net
