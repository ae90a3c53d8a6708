// The benchmark layouts of `fslam synth --layout` against the readers: the TUM and EuRoC readers return the
// generator's poses, images and depths, and EuRoC's body ground truth is the camera's moved by T_BS.
#include "fslam/data/synth_layouts.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "fslam/base/dataset_registry.h"
#include "fslam/base/ply.h"
#include "fslam/data/readers.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::data {
namespace {

namespace fs = std::filesystem;

SynthOptions small_options() {
  SynthOptions options;
  options.width = 160;
  options.height = 120;
  options.intrinsics = {80, 80, 80, 60};
  options.frames = 4;
  options.seed = 7;
  return options;
}

// Largest entry of |got − expected| over [tx ty tz qx qy qz qw], with q ≡ −q.
double pose_difference(const at::Tensor& got_pose, const base::Rigid3d& expected) {
  const std::array<double, 7> e = expected.to_array();
  const at::Tensor want = at::tensor(std::vector<double>(e.begin(), e.end()), at::kDouble);
  at::Tensor got = got_pose.to(at::kDouble).clone();
  if ((got.slice(0, 3) * want.slice(0, 3)).sum().item<double>() < 0) got.slice(0, 3).neg_();
  return (got - want).abs().max().item<double>();
}

TEST(SynthLayouts, TumReaderReturnsTheGeneratorsPosesImagesAndDepths) {
  const fs::path dir = fslam::testing::make_temp_dir("synth_tum");
  const SynthOptions options = small_options();
  const std::vector<base::Rigid3d> poses = write_synth_tum(dir, options, 0);
  ReaderOptions reader;
  reader.load_depth = true;
  const auto sequence = open_tum(dir, reader);
  ASSERT_EQ(sequence->size(), options.frames);
  EXPECT_EQ(sequence->intrinsics(), options.intrinsics);  // calibration.txt, native size
  const SynthScene scene(options, 0);
  for (int64_t f = 0; f < options.frames; ++f) {
    const Frame frame = sequence->read(f);
    ASSERT_TRUE(frame.cam_from_world.has_value()) << f;
    EXPECT_LT(pose_difference(*frame.cam_from_world, poses[f]), 1e-9) << f;
    EXPECT_NEAR(frame.timestamp, 1305031102.0 + f / 30.0, 1e-6) << f;
    const SynthView view = scene.render(f);
    EXPECT_TRUE(at::equal(frame.image, view.image)) << f;  // PNG is lossless
    ASSERT_TRUE(frame.depth.has_value());
    // 16-bit depth in units of 1/5000 m: rounding is the only loss.
    EXPECT_LE((*frame.depth - view.depth).abs().max().item<double>(), 0.5 / 5000 + 1e-6) << f;
  }
  // The map metrics' reference: frame 0 (every 10th), every 4th pixel; each point projects to its pixel of frame 0.
  const std::vector<Eigen::Vector3d> cloud = base::read_ply(dir / "gt_cloud.ply").points;
  ASSERT_EQ(cloud.size(), 30u * 40u);
  const at::Tensor depth0 = scene.render(0).depth;
  for (const size_t k : {size_t{0}, size_t{617}, size_t{1199}}) {
    const Eigen::Vector3d p = poses[0] * cloud[k];
    const int64_t u = static_cast<int64_t>(k % 40) * 4, v = static_cast<int64_t>(k / 40) * 4;
    EXPECT_NEAR(p.z(), depth0[v][u].item<double>(), 1e-5 * p.z()) << k;
    EXPECT_NEAR(80 * p.x() / p.z() + 80, u, 1e-3) << k;
    EXPECT_NEAR(80 * p.y() / p.z() + 60, v, 1e-3) << k;
  }
  fs::remove_all(dir);
}

TEST(SynthLayouts, EurocReaderReturnsTheCamerasPosesAndTheGroundTruthIsTheBodys) {
  const fs::path dir = fslam::testing::make_temp_dir("synth_euroc");
  const SynthOptions options = small_options();
  const base::Rigid3d body_from_cam = euroc_cam0_body_from_cam();
  const std::vector<base::Rigid3d> poses = write_synth_euroc(dir, options, 0, body_from_cam);
  const auto sequence = open_euroc(dir);
  ASSERT_EQ(sequence->size(), options.frames);
  EXPECT_EQ(sequence->intrinsics(), options.intrinsics);
  const SynthScene scene(options, 0);
  for (int64_t f = 0; f < options.frames; ++f) {
    const Frame frame = sequence->read(f);
    ASSERT_TRUE(frame.cam_from_world.has_value()) << f;  // the body's pose through T_BS (the reader's rule)
    EXPECT_LT(pose_difference(*frame.cam_from_world, poses[f]), 1e-9) << f;
    EXPECT_NEAR(frame.timestamp, 1403715273.0 + f * 0.05, 1e-6) << f;
    // Gray images: three equal channels.
    EXPECT_TRUE(at::equal(frame.image[0], frame.image[1]) && at::equal(frame.image[0], frame.image[2])) << f;
  }
  // fslam evaluate's ground truth: the body by default (DROID-SLAM's test_euroc.py), cam0 on request. The body's
  // centre is the camera's moved by T_BS's lever arm in the body frame: |c_B − c_C| = |t_BS| (6.89 cm).
  const base::DatasetInfo& euroc = base::dataset_info(base::Dataset::kEuroc);
  const base::Trajectory body = base::read_ground_truth(euroc, dir);
  base::GroundTruthOptions cam0_frame;
  cam0_frame.euroc_cam0 = true;
  const base::Trajectory cam0 = base::read_ground_truth(euroc, dir, cam0_frame);
  ASSERT_EQ(body.size(), poses.size());
  ASSERT_EQ(cam0.size(), poses.size());
  for (size_t f = 0; f < poses.size(); ++f) {
    const Eigen::Vector3d camera_centre = poses[f].inverse().translation;
    EXPECT_LT((cam0.positions[f] - camera_centre).norm(), 1e-12) << f;
    EXPECT_NEAR((body.positions[f] - camera_centre).norm(), body_from_cam.translation.norm(), 1e-12) << f;
    EXPECT_LT((body.positions[f] - (poses[f].inverse() * body_from_cam.inverse()).translation).norm(), 1e-12) << f;
  }
  EXPECT_NEAR(body_from_cam.translation.norm(), 0.0689, 1e-4);
  fs::remove_all(dir);
}

TEST(SynthLayouts, SequencesAreNamedAsTheBenchmarksAndBadRequestsAreErrors) {
  const fs::path dir = fslam::testing::make_temp_dir("synth_layouts");
  SynthOptions options = small_options();
  options.frames = 1;
  const std::vector<fs::path> tum = write_synth_sequences(dir / "tum", options, 2, SynthLayout::kTum);
  ASSERT_EQ(tum.size(), 2u);
  EXPECT_EQ(tum[0], dir / "tum" / "rgbd_dataset_freiburg1_360");
  EXPECT_EQ(tum[1], dir / "tum" / "rgbd_dataset_freiburg1_desk");
  EXPECT_EQ(write_synth_sequences(dir / "euroc", options, 1, SynthLayout::kEuroc).at(0), dir / "euroc" / "MH_01_easy");
  EXPECT_EQ(fslam::testing::error_of([&] { write_synth_sequences(dir / "x", options, 12, SynthLayout::kEuroc); }),
            "synth: --layout euroc names its scenes after the 11 evaluation sequences of EuRoC MAV: scenes must be in "
            "[1, 11], got 12");
  EXPECT_EQ(fslam::testing::error_of([] { synth_layout_from_name("kitti"); }),
            "synth: unknown layout 'kitti' (expected tartanair, tum or euroc)");
  EXPECT_EQ(synth_layout_from_name("tum"), SynthLayout::kTum);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fslam::data
