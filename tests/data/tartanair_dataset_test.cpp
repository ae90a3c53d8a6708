// TartanAir training data on a small generated set: frame graph (and its cache), clip sampler, augmentation
// consistency, validation split, and the loader's determinism.
#include "fslam/data/tartanair_dataset.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <system_error>

#include "fslam/data/clip_loader.h"
#include "fslam/data/synth.h"
#include "fslam/geom/projective.h"
#include "fslam/io/npy.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::data {
namespace {

namespace fs = std::filesystem;

class TartanAirDatasetTest : public ::testing::Test {
 protected:
  // The generated set is made once per build of this binary (keyed by its modification time and size) and shared
  // by the test processes that ctest starts, published by an atomic rename; each process copies it, because the
  // tests write caches and edit pose files.
  static void SetUpTestSuite() {
    const fs::path exe = fs::read_symlink("/proc/self/exe");
    const std::string stamp =
        std::to_string(fs::last_write_time(exe).time_since_epoch().count()) + "_" + std::to_string(fs::file_size(exe));
    const fs::path base = fs::temp_directory_path() / ("fslam_test_tartanair_base_" + stamp);
    if (!fs::is_regular_file(base / "complete")) {
      const fs::path tmp = base.string() + ".tmp" + std::to_string(::getpid());
      fs::remove_all(tmp);
      SynthOptions options;
      options.width = 320;
      options.height = 240;
      options.intrinsics = {160, 160, 160, 120};
      options.frames = 40;
      options.seed = 3;
      options.step = 0.08;
      write_synth_dataset(tmp, options, 2);
      std::ofstream(tmp / "complete") << "ok\n";
      std::error_code error;
      fs::rename(tmp, base, error);  // fails when another process published first: use theirs
      if (error) fs::remove_all(tmp);
      for (const auto& entry : fs::directory_iterator(fs::temp_directory_path())) {  // older builds' sets
        const std::string name = entry.path().filename().string();
        if (name.rfind("fslam_test_tartanair_base_", 0) == 0 && entry.path() != base &&
            name.find(".tmp") == std::string::npos) {
          fs::remove_all(entry.path(), error);
        }
      }
    }
    root_ = new fs::path(fs::temp_directory_path() / ("fslam_test_tartanair_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::copy(base, *root_, fs::copy_options::recursive);
    fs::remove(*root_ / "complete");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
  }
  static fs::path* root_;
};
fs::path* TartanAirDatasetTest::root_ = nullptr;

// DROID-SLAM's rule (data_readers/rgbd_utils.py compute_distance_matrix_flow) written out with the geometry layer
// (geom::project_edges): depth subsampled at pixels (s/2 + s·a, s/2 + s·b), invalid depth (< 0.01) filled with the
// frame's valid mean; grid intrinsics (fx/s, fy/s, (cx − s/2)/s, (cy − s/2)/s); the flows i→j and j→i, each pixel's
// magnitude clamped at 100 grid px; mean over the in-front pixels of both directions (× s = pixels), and the
// fraction of both directions' pixels in front.
double reference_mean_flow(const TartanAirSequence& seq, int64_t i, int64_t j, int64_t s, double depth_scale,
                           double* valid_fraction) {
  auto grid_disp = [&](int64_t f) {
    at::Tensor depth = (io::read_npy(seq.depths[f]).to(at::kFloat) / depth_scale)
                           .slice(0, s / 2, at::nullopt, s)
                           .slice(1, s / 2, at::nullopt, s);
    depth = at::where(at::isfinite(depth), depth, at::zeros_like(depth));
    const at::Tensor valid = depth >= 0.01;
    const at::Tensor mean = depth.masked_select(valid).mean();
    return at::where(valid, depth, mean).reciprocal();
  };
  const at::Tensor disps = at::stack({grid_disp(i), grid_disp(j)}).unsqueeze(0);
  std::vector<float> p;
  for (int64_t f : {i, j}) {
    const std::array<double, 7> pose = seq.cam_from_world[f].to_array();
    p.insert(p.end(), pose.begin(), pose.end());
  }
  const at::Tensor poses = at::tensor(p, at::kFloat).view({1, 2, 7});
  const auto& k = seq.intrinsics;
  const at::Tensor grid_k = at::tensor({static_cast<float>(k[0] / s), static_cast<float>(k[1] / s),
                                        static_cast<float>((k[2] - s / 2) / s), static_cast<float>((k[3] - s / 2) / s)})
                                .view({1, 1, 4})
                                .expand({1, 2, 4});
  const geom::EdgeProjection projection = geom::project_edges(
      poses, disps, grid_k, at::tensor({int64_t{0}, int64_t{1}}), at::tensor({int64_t{1}, int64_t{0}}), false);
  const at::Tensor grid =
      at::stack(at::meshgrid({at::arange(disps.size(2), at::kFloat), at::arange(disps.size(3), at::kFloat)}, "ij"))
          .flip(0)
          .permute({1, 2, 0});
  const at::Tensor magnitude = (projection.coords[0] - grid).norm(2, -1).clamp_max(100.0);
  const at::Tensor in_front = projection.in_front[0];
  *valid_fraction = in_front.to(at::kDouble).mean().item<double>();
  return (magnitude * s).masked_select(in_front).to(at::kDouble).mean().item<double>();
}

TEST_F(TartanAirDatasetTest, FrameGraphMatchesAReferenceAndIsCachedWithAVersionKey) {
  TartanAirOptions options;
  const TartanAirDataset dataset(*root_, Split::kAll, options);
  ASSERT_EQ(dataset.sequences().size(), 2u);
  const TartanAirSequence& seq = dataset.sequences()[0];
  EXPECT_EQ(seq.name, "synth_000/Easy/P000");
  EXPECT_EQ(seq.images.size(), 40u);
  EXPECT_FALSE(seq.graph_from_cache);
  int cache_files = 0;
  for (const auto& entry : fs::directory_iterator(seq.dir)) {
    const std::string name = entry.path().filename().string();
    cache_files += name.rfind("frame_graph_", 0) == 0 && entry.path().extension() == ".npy";
  }
  EXPECT_EQ(cache_files, 1);
  // Every pair, however far apart, is either in the graph with the reference flow, or below the validity threshold;
  // the graph is symmetric.
  int checked = 0;
  for (int64_t i : {0, 7, 20, 39}) {
    std::map<int64_t, float> row(seq.graph[i].begin(), seq.graph[i].end());
    for (int64_t j : {i - 39, i - 9, i - 1, i + 1, i + 3, i + 12, i + 39}) {
      if (j < 0 || j >= 40) continue;
      double fraction = 0;
      const double flow = reference_mean_flow(seq, i, j, options.graph_subsample, options.depth_scale, &fraction);
      if (fraction < options.min_valid_fraction) {
        EXPECT_EQ(row.count(j), 0u) << i << "," << j;
        continue;
      }
      ASSERT_EQ(row.count(j), 1u) << i << "," << j << " valid " << fraction;
      EXPECT_NEAR(row[j], flow, 1e-3 * flow + 1e-2) << i << "," << j;
      std::map<int64_t, float> back(seq.graph[j].begin(), seq.graph[j].end());
      EXPECT_EQ(back[i], row[j]) << j << "," << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 8);
  // Flow grows with the frame offset on a smooth path.
  std::map<int64_t, float> row(seq.graph[10].begin(), seq.graph[10].end());
  EXPECT_LT(row[11], row[14]);

  // Second open: from the cache, identical.
  const TartanAirDataset again(*root_, Split::kAll, options);
  EXPECT_TRUE(again.sequences()[0].graph_from_cache);
  EXPECT_EQ(again.sequences()[0].graph, seq.graph);
  // Other parameters → another key → rebuilt.
  TartanAirOptions other = options;
  other.graph_subsample = 8;
  EXPECT_FALSE(TartanAirDataset(*root_, Split::kAll, other).sequences()[0].graph_from_cache);
  // ... in its own file: the first parameters' cache is still there.
  EXPECT_TRUE(TartanAirDataset(*root_, Split::kAll, options).sequences()[0].graph_from_cache);
  // Edited poses → stale → rebuilt.
  const fs::path pose_file = seq.dir / "pose_left.txt";
  std::string text;
  {
    std::ifstream in(pose_file);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::ofstream(pose_file) << text << "";
  EXPECT_TRUE(TartanAirDataset(*root_, Split::kAll, options).sequences()[0].graph_from_cache);  // same content
  std::string edited = text;
  edited[3] = edited[3] == '1' ? '2' : '1';
  std::ofstream(pose_file) << edited;
  EXPECT_FALSE(TartanAirDataset(*root_, Split::kAll, options).sequences()[0].graph_from_cache);
  std::ofstream(pose_file) << text;
  EXPECT_TRUE(TartanAirDataset(*root_, Split::kAll, options).sequences()[0].graph_from_cache);
}

TEST_F(TartanAirDatasetTest, ValidationSplitHoldsOutListedSequences) {
  TartanAirOptions options;
  options.validation = {"synth_001"};
  const TartanAirDataset train(*root_, Split::kTrain, options);
  const TartanAirDataset val(*root_, Split::kValidation, options);
  ASSERT_EQ(train.sequences().size(), 1u);
  ASSERT_EQ(val.sequences().size(), 1u);
  EXPECT_EQ(train.sequences()[0].name, "synth_000/Easy/P000");
  EXPECT_EQ(val.sequences()[0].name, "synth_001/Easy/P000");
  options.validation = {"nothing"};
  EXPECT_THROW(TartanAirDataset(*root_, Split::kValidation, options), Error);
}

TEST_F(TartanAirDatasetTest, ClipsHave18EdgesChainedFlowsAndConsistentIntrinsics) {
  const TartanAirDataset dataset(*root_, Split::kAll);
  ClipOptions options;
  // A narrower flow band than the default [8, 96]: consecutive frames then see the surfaces from similar angles,
  // so the photometric warp below is sharp enough to detect 2 px of principal-point error.
  options.max_flow = 24;
  SamplerStats stats;
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 2; ++trial) {
    const Clip clip = sample_clip(dataset, options, rng, stats);
    EXPECT_EQ(clip.images.sizes(), at::IntArrayRef({6, 3, 384, 512}));
    EXPECT_EQ(clip.images.scalar_type(), at::kByte);
    EXPECT_EQ(clip.disps.sizes(), at::IntArrayRef({6, 384, 512}));
    EXPECT_EQ(clip.poses.sizes(), at::IntArrayRef({6, 7}));
    EXPECT_EQ(clip.intrinsics.sizes(), at::IntArrayRef({6, 4}));
    ASSERT_EQ(clip.ii.numel(), 18);
    EXPECT_TRUE(((clip.ii - clip.jj).abs() <= 2).all().item<bool>());
    EXPECT_FALSE((clip.ii == clip.jj).any().item<bool>());
    // Mean inverse depth is 1.
    EXPECT_NEAR(clip.disps.masked_select(clip.disps > 0).mean().item<double>(), 1.0, 1e-4);
    // Consecutive frames: distinct, and their graph flow is in [8, 96].
    const TartanAirSequence* seq = nullptr;
    for (const auto& s : dataset.sequences()) seq = s.name == clip.sequence ? &s : seq;
    ASSERT_NE(seq, nullptr);
    EXPECT_EQ(std::set<int64_t>(clip.frame_ids.begin(), clip.frame_ids.end()).size(), 6u);
    for (size_t f = 1; f < clip.frame_ids.size(); ++f) {
      std::map<int64_t, float> row(seq->graph[clip.frame_ids[f - 1]].begin(), seq->graph[clip.frame_ids[f - 1]].end());
      ASSERT_EQ(row.count(clip.frame_ids[f]), 1u);
      EXPECT_GE(row[clip.frame_ids[f]], 8.0);
      EXPECT_LE(row[clip.frame_ids[f]], 24.0);
    }
    // Scaled poses and normalised depths are consistent with the pixels: warping frame 1 onto frame 0 with the
    // induced flow matches frame 0 on visible pixels.
    const int64_t h = 384, w = 512;
    const at::Tensor ii = at::tensor({int64_t{0}}), jj = at::tensor({int64_t{1}});
    const at::Tensor image0 = clip.images[0].to(at::kFloat);
    at::Tensor mask;
    auto warp_error = [&](const at::Tensor& intrinsics, bool identity) {
      const geom::EdgeProjection proj =
          geom::project_edges(clip.poses.unsqueeze(0), clip.disps.unsqueeze(0), intrinsics.unsqueeze(0), ii, jj, false);
      const at::Tensor coords = identity ? geom::pixel_grid(h, w, clip.disps.options()) : proj.coords[0][0];
      const at::Tensor grid =
          at::stack({coords.select(-1, 0) / (w - 1) * 2 - 1, coords.select(-1, 1) / (h - 1) * 2 - 1}, -1).unsqueeze(0);
      const at::Tensor warped = at::grid_sampler(clip.images[1].unsqueeze(0).to(at::kFloat), grid, 0, 0, true)[0];
      if (!mask.defined()) {  // visible pixels under the true intrinsics
        const at::Tensor disp_j = at::grid_sampler(clip.disps[1].view({1, 1, h, w}), grid, 1, 0, true)[0][0];
        const at::Tensor disp_pred = clip.disps[0] / proj.points[0][0].select(-1, 2);
        mask = proj.valid[0][0] & (clip.disps[0] > 0) & ((disp_j - disp_pred).abs() < 0.01 * disp_pred);
      }
      return (warped - image0).abs().masked_select(mask.unsqueeze(0).expand({3, h, w})).mean().item<double>();
    };
    const double error = warp_error(clip.intrinsics, false);
    ASSERT_GT(mask.to(at::kFloat).mean().item<double>(), 0.2);
    const double identity = warp_error(clip.intrinsics, true);
    EXPECT_LT(error, 0.25 * identity) << "identity " << identity;
  }
  EXPECT_EQ(stats.clips.load(), 2);
}

// still_probability: a still clip is a valid chain of 5 distinct frames with one of them (not the first) shown twice
// in a row;
// the rest of the clip follows the flow range as before, and the fraction of still clips is the probability.
TEST_F(TartanAirDatasetTest, StillClipsShowOneFrameTwiceInARowAndKeepTheFlowRange) {
  const TartanAirDataset dataset(*root_, Split::kAll);
  ClipOptions options;
  options.max_flow = 24;
  options.still_probability = 0.25;
  SamplerStats stats;
  std::mt19937_64 rng(5);
  int64_t drawn = 0, still = 0;
  std::set<int64_t> held_positions;
  for (const TartanAirSequence& seq : dataset.sequences()) {
    for (int trial = 0; trial < 200; ++trial) {
      const std::vector<int64_t> frames = sample_clip_frames(seq, options, rng, stats);
      if (frames.empty()) continue;
      ++drawn;
      ASSERT_EQ(frames.size(), 6u);
      int64_t repeats = 0;
      for (size_t f = 1; f < frames.size(); ++f) {
        if (frames[f] == frames[f - 1]) {
          ++repeats;
          held_positions.insert(static_cast<int64_t>(f));
          continue;
        }
        std::map<int64_t, float> row(seq.graph[frames[f - 1]].begin(), seq.graph[frames[f - 1]].end());
        ASSERT_EQ(row.count(frames[f]), 1u);
        EXPECT_GE(row[frames[f]], 8.0);
        EXPECT_LE(row[frames[f]], 24.0);
      }
      ASSERT_LE(repeats, 1);
      still += repeats;
      EXPECT_EQ(std::set<int64_t>(frames.begin(), frames.end()).size(), static_cast<size_t>(6 - repeats));
    }
  }
  ASSERT_GT(drawn, 200);
  // Binomial: 0.25 ± 4.5 standard deviations of the draws' fraction.
  const double fraction = static_cast<double>(still) / static_cast<double>(drawn);
  EXPECT_NEAR(fraction, 0.25, 4.5 * std::sqrt(0.25 * 0.75 / static_cast<double>(drawn))) << still << " of " << drawn;
  // Any frame but the first may be held: the first two poses fix the training BA's gauge and scale, so they must
  // have a baseline.
  EXPECT_EQ(held_positions, (std::set<int64_t>{2, 3, 4, 5}));

  options.still_probability = 0;
  for (const TartanAirSequence& seq : dataset.sequences()) {
    for (int trial = 0; trial < 50; ++trial) {
      const std::vector<int64_t> frames = sample_clip_frames(seq, options, rng, stats);
      EXPECT_EQ(std::set<int64_t>(frames.begin(), frames.end()).size(), frames.size());
    }
  }
  options.still_probability = 1.5;
  EXPECT_THROW(options.check(), Error);
}

// Bilinear sample of a [C, H, W] float image at pixel coordinates [h, w, 2] (align_corners: pixel centres).
at::Tensor sample(const at::Tensor& image, const at::Tensor& coords) {
  const int64_t h = image.size(1), w = image.size(2);
  const at::Tensor grid =
      at::stack({coords.select(-1, 0) / (w - 1) * 2 - 1, coords.select(-1, 1) / (h - 1) * 2 - 1}, -1).unsqueeze(0);
  return at::grid_sampler(image.unsqueeze(0), grid, 0, 0, true)[0];
}

TEST_F(TartanAirDatasetTest, AugmentedIntrinsicsMapRaysToTheSameImageFeatures) {
  // A ray with normalised coordinates (x, y) lands at (fx'·x + cx', fy'·y + cy') in the clip and at
  // (fx·x + cx, fy·y + cy) in the native image: sampling the native image there must give the clip's pixels,
  // and a 2-native-pixel offset must not.
  const TartanAirDataset dataset(*root_, Split::kAll);
  ClipOptions options;
  options.brightness = options.contrast = options.saturation = options.hue = options.grayscale_probability = 0;
  SamplerStats stats;
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 2; ++trial) {
    const Clip clip = sample_clip(dataset, options, rng, stats);
    const TartanAirSequence* seq = nullptr;
    for (const auto& s : dataset.sequences()) seq = s.name == clip.sequence ? &s : seq;
    ASSERT_NE(seq, nullptr);
    const auto& k = seq->intrinsics;
    const at::Tensor kc = clip.intrinsics[0].to(at::kDouble);
    const double fx = kc[0].item<double>(), fy = kc[1].item<double>(), cx = kc[2].item<double>(),
                 cy = kc[3].item<double>();
    EXPECT_GE(fx / k[0], 0.8 - 1e-3);
    EXPECT_LE(fx / k[0], 1.2 * 384.0 / 240.0 + 1e-3);  // the 240-row images need ≥ 1.6 to cover 384 rows
    const at::Tensor pixels = geom::pixel_grid(384, 512, at::TensorOptions().dtype(at::kDouble));
    const at::Tensor native_x = (pixels.select(-1, 0) - cx) / fx * k[0] + k[2];
    const at::Tensor native_y = (pixels.select(-1, 1) - cy) / fy * k[1] + k[3];
    cv::Mat bgr = cv::imread(seq->images[clip.frame_ids[0]].string(), cv::IMREAD_COLOR), rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    const at::Tensor native =
        at::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, at::kByte).permute({2, 0, 1}).to(at::kFloat);
    const at::Tensor clip_image = clip.images[0].to(at::kFloat);
    auto error = [&](double dx, double dy) {
      const at::Tensor coords = at::stack({native_x + dx, native_y + dy}, -1).to(at::kFloat);
      return (sample(native, coords) - clip_image).abs().mean().item<double>();
    };
    const double aligned = error(0, 0);
    EXPECT_LT(aligned, 3.0);
    for (const auto& [dx, dy] : std::vector<std::pair<double, double>>{{2, 0}, {-2, 0}, {0, 2}, {0, -2}}) {
      EXPECT_GT(error(dx, dy), 1.5 * aligned) << dx << "," << dy;
    }
    // Depth: the clip's disparity · scale is 5 / native depth at the nearest native pixel.
    const at::Tensor depth = io::read_npy(seq->depths[clip.frame_ids[0]]).to(at::kFloat);
    const at::Tensor nx = native_x.round().clamp(0, seq->width - 1).to(at::kLong);
    const at::Tensor ny = native_y.round().clamp(0, seq->height - 1).to(at::kLong);
    const at::Tensor native_disp = 5.0 / depth.index({ny, nx});
    const at::Tensor ratio = (clip.disps[0] * clip.scale / native_disp).flatten();
    EXPECT_NEAR(std::get<0>(ratio.median(0)).item<double>(), 1.0, 0.01);
  }
}

// DROID-SLAM's rule written out: s = mean of the inverse depths > 0.01 (0 marks no depth, 0.005 is too small to
// count): {0.005, 1, 3} → 2; none above 0.01 → 1. DPVO's: 0.7 · the 0.98 quantile of all values.
TEST(ClipScale, MeanOfTheInverseDepthsAbove0_01OrDpvoQuantile) {
  EXPECT_DOUBLE_EQ(clip_scale(at::tensor({0.0f, 0.005f, 1.0f, 3.0f}).view({1, 2, 2}), false), 2.0);
  EXPECT_DOUBLE_EQ(clip_scale(at::tensor({0.0f, 0.005f, 0.01f}), false), 1.0);
  // 51 values 0..50: the 0.98 quantile interpolates at position 49 → 49.
  EXPECT_NEAR(clip_scale(at::arange(51, at::kFloat), true), 0.7 * 49.0, 1e-9);
}

TEST_F(TartanAirDatasetTest, ImpossibleFlowRangeIsAnErrorNamingTheThreshold) {
  const TartanAirDataset dataset(*root_, Split::kAll);
  ClipOptions options;
  options.min_flow = 900;
  options.max_flow = 1000;
  options.max_attempts = 5;
  SamplerStats stats;
  std::mt19937_64 rng(1);
  try {
    sample_clip(dataset, options, rng, stats);
    ADD_FAILURE() << "no error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("[900, 1000]"), std::string::npos) << error.what();
  }
  EXPECT_EQ(stats.skipped_no_neighbour.load(), 5);
}

TEST_F(TartanAirDatasetTest, LoaderIsDeterministicPerSeedAndRank) {
  auto dataset = std::make_shared<const TartanAirDataset>(*root_, Split::kAll);
  ClipOptions clip;
  clip.height = 128;  // small crops keep the test fast
  clip.width = 160;
  auto draw = [&](int64_t workers, uint64_t seed, int64_t rank, int64_t start, int n) {
    LoaderOptions options;
    options.workers = workers;
    options.queue_size = 3;
    options.seed = seed;
    options.rank = rank;
    options.start_index = start;
    ClipLoader loader(dataset, clip, options);
    std::vector<Clip> clips;
    for (int k = 0; k < n; ++k) clips.push_back(loader.next());
    EXPECT_EQ(loader.position(), start + n);
    return clips;
  };
  const auto a = draw(2, 5, 0, 0, 4);
  const auto b = draw(1, 5, 0, 0, 4);
  const auto c = draw(2, 5, 1, 0, 4);
  const auto resumed = draw(2, 5, 0, 2, 2);
  int same_as_rank1 = 0;
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(a[k].frame_ids, b[k].frame_ids) << k;
    EXPECT_EQ(a[k].sequence, b[k].sequence);
    EXPECT_TRUE(at::equal(a[k].images, b[k].images)) << k;
    EXPECT_TRUE(at::equal(a[k].poses, b[k].poses)) << k;
    same_as_rank1 += a[k].frame_ids == c[k].frame_ids;
  }
  EXPECT_LT(same_as_rank1, 2);
  EXPECT_TRUE(at::equal(resumed[0].images, a[2].images));
  EXPECT_TRUE(at::equal(resumed[1].disps, a[3].disps));
}

}  // namespace
}  // namespace fslam::data
