// The synthetic generator against the geometry: the TartanAir reader returns its poses, and the flow induced by its
// depth and poses warps one frame onto another.
#include "fslam/data/synth.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fslam/base/ply.h"
#include "fslam/data/readers.h"
#include "fslam/geom/projective.h"
#include "fslam/io/npy.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::data {
namespace {

namespace fs = std::filesystem;

SynthOptions small_options(int64_t frames) {
  SynthOptions options;
  options.frames = frames;
  options.seed = 7;
  options.exposure_variation = 0;  // the warp test compares raw intensities
  return options;
}

at::Tensor pose_tensor(const base::Rigid3d& cam_from_world) {
  const std::array<double, 7> p = cam_from_world.to_array();
  return at::tensor(std::vector<double>(p.begin(), p.end()), at::kDouble);
}

TEST(Synth, TartanAirReaderReturnsTheGeneratorsPosesImagesAndDepths) {
  const fs::path dir = testing::make_temp_dir("synth_layout");
  SynthOptions options = small_options(6);
  options.exposure_variation = 0.1;
  const auto poses = write_synth_scene(dir, options, 0);
  ASSERT_EQ(poses.size(), 6u);
  EXPECT_TRUE(fs::is_regular_file(dir / "image_left/000000_left.png"));
  EXPECT_TRUE(fs::is_regular_file(dir / "depth_left/000005_left_depth.npy"));
  const at::Tensor depth_file = io::read_npy(dir / "depth_left/000003_left_depth.npy");
  EXPECT_EQ(depth_file.scalar_type(), at::kFloat);
  EXPECT_EQ(depth_file.sizes(), at::IntArrayRef({480, 640}));

  ReaderOptions reader_options;
  reader_options.load_depth = true;
  auto seq = open_sequence(dir, reader_options);
  ASSERT_EQ(seq->size(), 6);
  EXPECT_EQ(seq->intrinsics(), (std::array<double, 4>{320, 320, 320, 240}));
  const SynthScene scene(options, 0);
  for (int64_t f = 0; f < 6; ++f) {
    const Frame frame = seq->read(f);
    ASSERT_TRUE(frame.cam_from_world.has_value());
    at::Tensor expected = pose_tensor(poses[f]);
    at::Tensor got = *frame.cam_from_world;
    if ((got.slice(0, 3) * expected.slice(0, 3)).sum().item<double>() < 0) got.slice(0, 3).neg_();  // q ≡ −q
    EXPECT_LT((got - expected).abs().max().item<double>(), 1e-10) << f << "\n" << got << expected;
    if (f == 0 || f == 5) {
      const SynthView view = scene.render(f);
      EXPECT_TRUE(at::equal(frame.image, view.image)) << f;  // PNG is lossless
      EXPECT_TRUE(at::equal(*frame.depth, view.depth)) << f;
    }
  }
  // The reference cloud: frame 0 (every 10th frame), every 4th pixel, back-projected into the world; each point
  // projects to its pixel in frame 0 at the rendered depth.
  const std::vector<Eigen::Vector3d> cloud = base::read_ply(dir / "gt_cloud.ply").points;
  ASSERT_EQ(cloud.size(), 120u * 160u);
  const at::Tensor depth0 = scene.render(0).depth;
  for (const size_t k : {size_t{0}, size_t{5000}, size_t{19199}}) {
    const Eigen::Vector3d p = poses[0] * cloud[k];
    const int64_t u = static_cast<int64_t>(k % 160) * 4, v = static_cast<int64_t>(k / 160) * 4;
    EXPECT_NEAR(p.z(), depth0[v][u].item<double>(), 1e-5 * p.z()) << k;
    EXPECT_NEAR(320 * p.x() / p.z() + 320, u, 1e-3) << k;
    EXPECT_NEAR(320 * p.y() / p.z() + 240, v, 1e-3) << k;
  }
  // Same seed → same scene; another seed or scene index → another (checked on small renders).
  SynthOptions small = options;
  small.width = 160;
  small.height = 120;
  small.intrinsics = {80, 80, 80, 60};
  SynthOptions other = small;
  other.seed = 8;
  const at::Tensor reference = SynthScene(small, 0).render(2).image;
  EXPECT_TRUE(at::equal(SynthScene(small, 0).render(2).image, reference));
  EXPECT_FALSE(at::equal(SynthScene(other, 0).render(2).image, reference));
  EXPECT_FALSE(at::equal(SynthScene(small, 1).render(2).image, reference));
  fs::remove_all(dir);
}

struct WarpResult {
  double photometric_error;  // mean |I_i − I_j(warp)| over valid, unoccluded pixels (0..255)
  double identity_error;     // the same without warping
  double valid_fraction;
  double mean_flow;  // px
};

WarpResult warp(const SynthScene& scene, int64_t i, int64_t j) {
  const SynthView vi = scene.render(i), vj = scene.render(j);
  const at::Tensor poses = at::stack({pose_tensor(scene.cam_from_world(i)), pose_tensor(scene.cam_from_world(j))})
                               .to(at::kFloat)
                               .unsqueeze(0);
  const at::Tensor disps = at::stack({vi.depth.reciprocal(), vj.depth.reciprocal()}).unsqueeze(0);
  const at::Tensor intrinsics = at::tensor({160.f, 160.f, 160.f, 120.f}).view({1, 1, 4}).expand({1, 2, 4});
  const at::Tensor ii = at::tensor({int64_t{0}}), jj = at::tensor({int64_t{1}});
  const geom::EdgeProjection proj = geom::project_edges(poses, disps, intrinsics, ii, jj, false);
  const int64_t h = 240, w = 320;
  const at::Tensor coords = proj.coords[0][0];  // [h, w, 2]
  at::Tensor grid = at::stack({coords.select(-1, 0) / (w - 1) * 2 - 1, coords.select(-1, 1) / (h - 1) * 2 - 1}, -1);
  grid = grid.unsqueeze(0);
  const at::Tensor warped = at::grid_sampler(vj.image.unsqueeze(0).to(at::kFloat), grid, 0, 0, true)[0];
  const at::Tensor depth_j = at::grid_sampler(vj.depth.view({1, 1, h, w}), grid, 0, 0, true)[0][0];
  // The point's depth in camera j: X = T_ji·(x, y, 1, d) is the point scaled by d.
  const at::Tensor z_in_j = proj.points[0][0].select(-1, 2) / disps[0][0];
  const at::Tensor unoccluded = (depth_j - z_in_j).abs() < 0.01 * z_in_j;
  // Keep one pixel away from the image border (bilinear sampling needs both neighbours).
  const at::Tensor inside = (coords.select(-1, 0) > 0) & (coords.select(-1, 0) < w - 1) & (coords.select(-1, 1) > 0) &
                            (coords.select(-1, 1) < h - 1);
  const at::Tensor mask = proj.valid[0][0] & unoccluded & inside;
  const at::Tensor image_i = vi.image.to(at::kFloat);
  const at::Tensor m = mask.unsqueeze(0).expand({3, h, w});
  WarpResult r;
  r.valid_fraction = mask.to(at::kFloat).mean().item<double>();
  r.photometric_error = (warped - image_i).abs().masked_select(m).mean().item<double>();
  r.identity_error = (vj.image.to(at::kFloat) - image_i).abs().masked_select(m).mean().item<double>();
  r.mean_flow =
      (coords - geom::pixel_grid(h, w, coords.options())).norm(2, -1).masked_select(mask).mean().item<double>();
  return r;
}

TEST(Synth, InducedFlowWarpsFrameIOntoFrameJ) {
  SynthOptions options = small_options(40);  // half of TartanAir's size keeps the test fast
  options.width = 320;
  options.height = 240;
  options.intrinsics = {160, 160, 160, 120};
  const SynthScene scene(options, 3);
  for (const auto& [i, j] : std::vector<std::pair<int64_t, int64_t>>{{0, 1}, {10, 14}, {20, 26}}) {
    const WarpResult r = warp(scene, i, j);
    EXPECT_GT(r.valid_fraction, 0.3) << i << "->" << j;
    // Lambertian shading and exact depth: only bilinear resampling of the texture remains.
    EXPECT_LT(r.photometric_error, 4.0) << i << "->" << j << " flow " << r.mean_flow;
    EXPECT_GT(r.identity_error, 2.5 * r.photometric_error) << i << "->" << j << " flow " << r.mean_flow;
    EXPECT_GT(r.mean_flow, 0.5);
  }
  // The camera moves smoothly: a few px of flow between neighbouring frames (at 320x240).
  const WarpResult step = warp(scene, 5, 6);
  EXPECT_GT(step.mean_flow, 0.5);
  EXPECT_LT(step.mean_flow, 20.0);
}

TEST(Synth, ImageTexturesAreUsedWhenGiven) {
  const fs::path dir = testing::make_temp_dir("synth_textures");
  for (int t = 0; t < 2; ++t) {
    cv::Mat texture(64, 96, CV_8UC3);
    cv::randu(texture, cv::Scalar(0, 0, 0), cv::Scalar(255, 255, 255));
    cv::imwrite((dir / ("t" + std::to_string(t) + ".png")).string(), texture);
  }
  SynthOptions options = small_options(2);
  options.width = 160;
  options.height = 120;
  options.intrinsics = {80, 80, 80, 60};
  const SynthView procedural = SynthScene(options, 0).render(0);
  options.texture_dir = dir;
  const SynthView textured = SynthScene(options, 0).render(0);
  EXPECT_TRUE(at::equal(procedural.depth, textured.depth));   // same geometry
  EXPECT_FALSE(at::equal(procedural.image, textured.image));  // other surfaces
  fs::remove_all(dir);
}

TEST(Synth, BadOptionsAreErrors) {
  SynthOptions options;
  options.frames = 0;
  EXPECT_THROW(SynthScene(options, 0), Error);
  options.frames = 5;
  options.texture_dir = "/nonexistent/textures";
  EXPECT_THROW(SynthScene(options, 0), Error);
  const fs::path empty = testing::make_temp_dir("synth_tex_empty");
  options.texture_dir = empty;
  EXPECT_THROW(SynthScene(options, 0), Error);
  fs::remove_all(empty);
}

}  // namespace
}  // namespace fslam::data
