// The multi-view filtered cloud on a synthetic scene with exact geometry: a tilted plane seen by five cameras.
#include "fslam/slam/point_cloud.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "fslam/geom/se3.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

constexpr int64_t kFrames = 5, kHeight = 24, kWidth = 32, kScale = 4;
// The world plane Z = kPlaneZ + kSlope·X.
constexpr double kPlaneZ = 3.0, kSlope = 0.2;

struct Scene {
  at::Tensor poses, disps, intrinsics, images;
  at::Tensor world;  // [N, h, w, 3] the exact surface point of every pixel
};

// Cameras translating along x (and a little in z) with small rotations; each pixel's inverse depth is where its
// ray meets the plane: c + s·Rᵀr with c the camera centre, r = ((x − cx)/fx, (y − cy)/fy, 1) and depth s.
Scene make_scene() {
  Scene scene;
  at::Tensor xi = at::zeros({kFrames, 6}, at::kDouble);
  for (int64_t k = 0; k < kFrames; ++k) {
    xi[k][0] = -0.06 * k;
    xi[k][2] = 0.02 * k;
    xi[k][4] = 0.01 * k;  // rotation about y
  }
  scene.poses = geom::se3::exp(xi);  // world→camera
  const double fx = 20, fy = 20, cx = 15.5, cy = 11.5;
  scene.intrinsics = at::tensor({fx, fy, cx, cy}, at::kDouble).repeat({kFrames, 1});
  const at::Tensor rotation = geom::se3::matrix(scene.poses).narrow(1, 0, 3).narrow(2, 0, 3);  // [N, 3, 3]
  const at::Tensor centre = geom::se3::inv(scene.poses).narrow(1, 0, 3);                       // [N, 3]
  const at::Tensor ys = at::arange(kHeight, at::kDouble).view({kHeight, 1}).expand({kHeight, kWidth});
  const at::Tensor xs = at::arange(kWidth, at::kDouble).view({1, kWidth}).expand({kHeight, kWidth});
  const at::Tensor rays = at::stack({(xs - cx) / fx, (ys - cy) / fy, at::ones_like(xs)}, -1);  // [h, w, 3]
  const at::Tensor world_rays = at::einsum("nji,hwj->nhwi", {rotation, rays});                 // Rᵀ·r
  const at::Tensor c = centre.view({kFrames, 1, 1, 3});
  const at::Tensor depth = (kPlaneZ + kSlope * c.select(-1, 0) - c.select(-1, 2)) /
                           (world_rays.select(-1, 2) - kSlope * world_rays.select(-1, 0));
  scene.disps = (1.0 / depth).to(at::kFloat);
  scene.world = (c + depth.unsqueeze(-1) * world_rays).to(at::kFloat);
  // Each grid pixel's 4×4 block: two shades whose mean is the pixel's colour (7·x, 10·y, 40·frame) + (1, 1, 1).
  at::Tensor base = at::stack({xs * 7, ys * 10, at::zeros_like(xs)}, 0).unsqueeze(0).repeat({kFrames, 1, 1, 1});
  base.select(1, 2).add_(40 * at::arange(kFrames, at::kDouble).view({kFrames, 1, 1}));
  at::Tensor images = base.repeat_interleave(kScale, 2).repeat_interleave(kScale, 3);
  const at::Tensor checker = (at::arange(kHeight * kScale).view({-1, 1}) + at::arange(kWidth * kScale)).remainder(2);
  scene.images = (images + 2 * checker.to(at::kDouble)).to(at::kByte);
  scene.poses = scene.poses.to(at::kFloat);
  scene.intrinsics = scene.intrinsics.to(at::kFloat);
  return scene;
}

// Pixels whose ray stays at least `margin` grid pixels inside every frame within two of it (for this motion the
// induced flow is below 5 pixels between frames two apart).
at::Tensor interior(int64_t margin) {
  at::Tensor mask = at::zeros({kFrames, kHeight, kWidth}, at::kBool);
  mask.narrow(1, margin, kHeight - 2 * margin).narrow(2, margin, kWidth - 2 * margin).fill_(true);
  return mask;
}

TEST(PointCloud, ExactDepthsKeepEveryInteriorPixelOnTheSurface) {
  const Scene scene = make_scene();
  PointCloudOptions options;
  options.min_disp_ratio = 0;  // the plane's depth varies: keep its far part
  const PointCloud cloud = filtered_point_cloud(scene.poses, scene.disps, scene.intrinsics, scene.images, options);
  const at::Tensor inner = interior(6);
  EXPECT_TRUE(cloud.kept.index({inner}).all().item<bool>());
  // The end keyframes have two neighbours only on one side: min_views 2 still holds.
  ASSERT_EQ(cloud.points.size(0), cloud.kept.sum().item<int64_t>());
  EXPECT_GT(cloud.points.size(0), inner.sum().item<int64_t>());
  // Every point is its pixel's exact surface point; colours are the blocks' means.
  const at::Tensor expected = scene.world.index({cloud.kept});
  EXPECT_LT((cloud.points - expected).abs().max().item<double>(), 1e-4);
  const at::Tensor on_plane = cloud.points.select(1, 2) - kSlope * cloud.points.select(1, 0) - kPlaneZ;
  EXPECT_LT(on_plane.abs().max().item<double>(), 1e-4);
  const at::Tensor ys = at::arange(kHeight).view({1, kHeight, 1}).expand({kFrames, kHeight, kWidth});
  const at::Tensor xs = at::arange(kWidth).view({1, 1, kWidth}).expand({kFrames, kHeight, kWidth});
  const at::Tensor frames = at::arange(kFrames).view({kFrames, 1, 1}).expand({kFrames, kHeight, kWidth});
  const at::Tensor expected_colors =
      at::stack({xs * 7 + 1, ys * 10 + 1, frames * 40 + 1}, -1).index({cloud.kept}).to(at::kByte);
  EXPECT_TRUE(at::equal(cloud.colors, expected_colors));
  EXPECT_TRUE(at::equal(cloud.keyframe, frames.index({cloud.kept})));
}

TEST(PointCloud, ACorruptedRegionIsRemovedAndOnlyThere) {
  const Scene exact = make_scene();
  at::Tensor patch = at::zeros({kHeight, kWidth}, at::kBool);
  patch.narrow(0, 8, 6).narrow(1, 12, 6).fill_(true);
  PointCloudOptions options;
  options.min_disp_ratio = 0;
  const at::Tensor inner = interior(6);
  for (const double factor : {1.3, 1.02}) {
    // Depth off by `factor` in a patch of keyframe 2; its neighbours see the true surface there.
    const at::Tensor disps = exact.disps.clone();
    disps[2].masked_fill_(patch, 0).add_(exact.disps[2] * factor * patch.to(at::kFloat));
    const PointCloud cloud = filtered_point_cloud(exact.poses, disps, exact.intrinsics, exact.images, options);
    const at::Tensor kept2 = cloud.kept[2];
    if (factor > 1 + options.relative_threshold) {
      EXPECT_FALSE(kept2.index({patch}).any().item<bool>());
    } else {
      EXPECT_TRUE(kept2.index({patch}).all().item<bool>());  // within the threshold
    }
    // Keyframe 2 elsewhere, and keyframes 1 and 3 (three neighbours each, two of them exact), keep every pixel.
    EXPECT_TRUE(kept2.index({inner[2] & patch.logical_not()}).all().item<bool>());
    EXPECT_TRUE(cloud.kept[1].index({inner[1]}).all().item<bool>());
    EXPECT_TRUE(cloud.kept[3].index({inner[3]}).all().item<bool>());
  }
}

TEST(PointCloud, FarPixelsAndBadInputs) {
  const Scene scene = make_scene();
  // DROID-SLAM's rule drops pixels below min_disp_ratio of their keyframe's mean inverse depth.
  PointCloudOptions options;
  options.min_disp_ratio = 1.0;
  const PointCloud cloud = filtered_point_cloud(scene.poses, scene.disps, scene.intrinsics, scene.images, options);
  const at::Tensor mean = scene.disps.mean({1, 2}, true).expand_as(scene.disps);
  EXPECT_FALSE(cloud.kept.index({scene.disps <= mean}).any().item<bool>());
  EXPECT_TRUE(cloud.kept.any().item<bool>());

  EXPECT_THROW(filtered_point_cloud(scene.poses, scene.disps, scene.intrinsics, scene.images.narrow(2, 0, 90)),
               fslam::Error);
  EXPECT_THROW(filtered_point_cloud(scene.poses.narrow(0, 0, 4), scene.disps, scene.intrinsics, scene.images),
               fslam::Error);
  options.min_views = 0;
  EXPECT_THROW(filtered_point_cloud(scene.poses, scene.disps, scene.intrinsics, scene.images, options), fslam::Error);
}

}  // namespace
}  // namespace fslam::slam
