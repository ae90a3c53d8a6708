#include "fslam/corr/corr_reference.h"

#include <ATen/ATen.h>

#include <vector>

#include "fslam/util/check.h"

namespace fslam::corr {

at::Tensor reference_lookup(const at::Tensor& volume, const at::Tensor& coords, int64_t radius) {
  FSLAM_CHECK(volume.dim() == 5 && coords.dim() == 4 && coords.size(3) == 2, "reference_lookup: volume ",
              volume.sizes(), " / coords ", coords.sizes());
  const int64_t M = volume.size(0), h = volume.size(1), w = volume.size(2), h2 = volume.size(3), w2 = volume.size(4);
  // align_corners = true maps -1..1 to pixel centres 0..size-1, which needs size >= 2.
  FSLAM_CHECK(h2 >= 2 && w2 >= 2, "reference_lookup: grid_sample convention needs levels of at least 2x2, got ", h2,
              "x", w2);
  const int64_t D = 2 * radius + 1, P = M * h * w;
  const at::Tensor offsets = at::arange(-radius, radius + 1, coords.options());
  const at::Tensor flat = coords.reshape({P, 2});
  // grid[p, i, j] = (x + offsets[i], y + offsets[j]): dimension 1 is the x-offset, so channel = i·D + j.
  const at::Tensor x = flat.select(1, 0).view({P, 1, 1}) + offsets.view({1, D, 1});
  const at::Tensor y = flat.select(1, 1).view({P, 1, 1}) + offsets.view({1, 1, D});
  const at::Tensor gx = (x * (2.0 / static_cast<double>(w2 - 1)) - 1.0).expand({P, D, D});
  const at::Tensor gy = (y * (2.0 / static_cast<double>(h2 - 1)) - 1.0).expand({P, D, D});
  const at::Tensor grid = at::stack({gx, gy}, 3).to(volume.scalar_type());
  const at::Tensor sampled = at::grid_sampler(volume.reshape({P, 1, h2, w2}), grid, /*interpolation=bilinear*/ 0,
                                              /*padding=zeros*/ 0, /*align_corners=*/true);
  return sampled.view({M, h, w, D * D}).permute({0, 3, 1, 2});
}

at::Tensor reference_correlation(const at::Tensor& fmaps, const at::Tensor& ii, const at::Tensor& jj,
                                 const at::Tensor& coords, const CorrOptions& options) {
  options.check();
  const int64_t B = fmaps.size(0), C = fmaps.size(2), h = fmaps.size(3), w = fmaps.size(4), E = ii.size(0);
  const at::Tensor f1 = fmaps.index_select(1, ii.to(fmaps.device())).reshape({B * E, C, h * w});
  const at::Tensor f2 = fmaps.index_select(1, jj.to(fmaps.device())).reshape({B * E, C, h * w});
  at::Tensor volume = (at::matmul(f1.transpose(1, 2), f2) * options.factor(C)).reshape({B * E * h * w, 1, h, w});
  const at::Tensor flat = coords.reshape({B * E, h, w, 2});
  std::vector<at::Tensor> levels;
  for (int64_t l = 0; l < options.levels; ++l) {
    if (l > 0) volume = at::avg_pool2d(volume, {2, 2}, {2, 2});
    const at::Tensor level = volume.view({B * E, h, w, volume.size(2), volume.size(3)});
    levels.push_back(reference_lookup(level, flat / static_cast<double>(int64_t{1} << l), options.radius));
  }
  return at::cat(levels, 1).reshape({B, E, options.channels(), h, w});
}

}  // namespace fslam::corr
