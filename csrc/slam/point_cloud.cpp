#include "fslam/slam/point_cloud.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cstdlib>

#include "fslam/geom/projective.h"
#include "fslam/geom/se3.h"
#include "fslam/util/check.h"

namespace fslam::slam {

void PointCloudOptions::check() const {
  FSLAM_CHECK(neighbors >= 1, "point cloud: neighbors must be >= 1, got ", neighbors);
  FSLAM_CHECK(min_views >= 1, "point cloud: min_views must be >= 1, got ", min_views);
  FSLAM_CHECK(relative_threshold > 0, "point cloud: relative_threshold must be > 0, got ", relative_threshold);
  FSLAM_CHECK(min_disp_ratio >= 0, "point cloud: min_disp_ratio must be >= 0, got ", min_disp_ratio);
}

namespace {

// How many neighbours j = i + offset (|offset| ≤ k) agree with each pixel of each keyframe i: [N, h, w] int64.
at::Tensor agreeing_views(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                          const PointCloudOptions& options) {
  const int64_t n = disps.size(0), h = disps.size(1), w = disps.size(2);
  at::Tensor count = at::zeros({n, h, w}, disps.options().dtype(at::kLong));
  const at::TensorOptions index_options = disps.options().dtype(at::kLong);
  for (int64_t offset = -options.neighbors; offset <= options.neighbors; ++offset) {
    if (offset == 0 || std::abs(offset) >= n) continue;
    const at::Tensor ii = at::arange(std::max<int64_t>(0, -offset), std::min(n, n - offset), index_options);
    const at::Tensor jj = ii + offset;
    const geom::EdgeProjection projection =
        geom::project_edges(poses.unsqueeze(0), disps.unsqueeze(0), intrinsics.unsqueeze(0), ii, jj, false);
    const at::Tensor points = projection.points.squeeze(0);  // [E, h, w, 4]
    const at::Tensor projected_disp = points.select(-1, 3) / points.select(-1, 2);
    // Bilinear D_j at u_j (align_corners: pixel centres at integer coordinates).
    const at::Tensor coords = projection.coords.squeeze(0);
    const at::Tensor grid = at::stack({coords.select(-1, 0) * (2.0 / std::max<int64_t>(w - 1, 1)) - 1,
                                       coords.select(-1, 1) * (2.0 / std::max<int64_t>(h - 1, 1)) - 1},
                                      -1);
    const at::Tensor sampled = at::grid_sampler(disps.index_select(0, jj).unsqueeze(1), grid, 0, 0, true).squeeze(1);
    const at::Tensor agree = projection.valid.squeeze(0) & (projected_disp > 0) &
                             ((sampled - projected_disp).abs() <= options.relative_threshold * projected_disp);
    count.index_add_(0, ii, agree.to(at::kLong));
  }
  return count;
}

}  // namespace

PointCloud filtered_point_cloud(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                const at::Tensor& images, const PointCloudOptions& options) {
  options.check();
  FSLAM_CHECK(disps.dim() == 3, "point cloud: disps must be [N, h, w], got ", disps.sizes());
  const int64_t n = disps.size(0), h = disps.size(1), w = disps.size(2);
  FSLAM_CHECK(poses.dim() == 2 && poses.size(0) == n && poses.size(1) == 7, "point cloud: poses must be [", n,
              ", 7], got ", poses.sizes());
  FSLAM_CHECK(intrinsics.dim() == 2 && intrinsics.size(0) == n && intrinsics.size(1) == 4,
              "point cloud: intrinsics must be [", n, ", 4], got ", intrinsics.sizes());
  FSLAM_CHECK(images.dim() == 4 && images.size(0) == n && images.size(1) == 3 && images.scalar_type() == at::kByte,
              "point cloud: images must be uint8 [", n, ", 3, H, W], got ", images.sizes(), " ", images.scalar_type());
  const int64_t scale = images.size(2) / h;
  FSLAM_CHECK(scale >= 1 && images.size(2) == scale * h && images.size(3) == scale * w, "point cloud: images ",
              images.sizes(), " are not a whole multiple of the ", h, "x", w, " grid");
  const at::Tensor d = disps.to(at::kFloat);
  const at::Tensor t = poses.to(at::kFloat), k = intrinsics.to(at::kFloat);

  PointCloud cloud;
  const at::Tensor finite = at::isfinite(d);
  const at::Tensor mean_disp =
      at::where(finite, d, at::zeros_like(d)).sum({1, 2}, true) / finite.sum({1, 2}, true).clamp_min(1);
  cloud.kept = finite & (d > 0) & (d > options.min_disp_ratio * mean_disp) &
               (agreeing_views(t, at::where(finite, d, at::zeros_like(d)), k, options) >= options.min_views);

  // Camera points (x/d, y/d, 1/d) of the kept pixels, moved to the world by T_i⁻¹.
  const at::Tensor homogeneous = geom::iproj(d, k);  // [N, h, w, 4]
  const at::Tensor camera = homogeneous.narrow(-1, 0, 3) / homogeneous.narrow(-1, 3, 1);
  const at::Tensor world = geom::se3::act(geom::se3::inv(t).view({n, 1, 1, 7}), camera);
  cloud.points = world.index({cloud.kept});
  const at::Tensor block_colors =
      at::avg_pool2d(images.to(at::kFloat), {scale, scale}).round().to(at::kByte).permute({0, 2, 3, 1});
  cloud.colors = block_colors.index({cloud.kept});
  cloud.keyframe = at::arange(n, d.options().dtype(at::kLong)).view({n, 1, 1}).expand({n, h, w}).index({cloud.kept});
  return cloud;
}

}  // namespace fslam::slam
