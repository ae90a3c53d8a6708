// slam::run_slam, the run behind `fslam slam`: a rendered loop through the library entry point (progress per frame,
// outputs in the directory, the ATE against the truth), a stop flag that ends the input, and an empty input.
#include "fslam/slam/slam_run.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "fslam/slam/oracle_flow_source.h"
#include "fslam/util/check.h"
#include "oracle_run.h"
#include "test_support.h"

namespace fslam::slam {
namespace {

// The rendered loop as a data::Sequence (frames rendered on demand).
class RenderedLoop : public data::Sequence {
 public:
  RenderedLoop(const testing::LoopPathOptions& path, int64_t frames)
      : options_(testing::scene_options(path)), scene_(options_, 0), path_(testing::loop_path(scene_, path)) {
    path_.resize(static_cast<size_t>(frames));
  }
  int64_t size() const override { return static_cast<int64_t>(path_.size()); }
  data::Frame read(int64_t index) override { return testing::render_frame(scene_, options_, path_[index], index); }
  std::string name() const override { return "rendered loop"; }
  std::array<double, 4> intrinsics() const override { return options_.intrinsics; }
  int64_t height() const override { return options_.height; }
  int64_t width() const override { return options_.width; }

 private:
  data::SynthOptions options_;
  data::SynthScene scene_;
  std::vector<base::Rigid3d> path_;
};

testing::LoopPathOptions short_loop() {
  testing::LoopPathOptions path;
  path.loop_frames = 48;
  return path;
}

TEST(SlamRun, RunsALoopReportingEveryFrameAndWritesItsOutputs) {
  at::set_num_threads(1);
  const auto dir = fslam::testing::make_temp_dir("slam_run");
  SlamRunOptions options;
  options.slam = testing::small_grid_options();
  options.output = dir / "run";
  options.config_yaml = "slam:\n  warmup: 6\n";
  options.plot = true;
  FrameInput input(std::make_unique<RenderedLoop>(short_loop(), 48));
  int64_t reports = 0, last = 0;
  const SlamRunSummary summary =
      run_slam(options, input, std::make_shared<OracleFlowSource>(), [&](const SlamProgress& p) {
        ++reports;
        EXPECT_EQ(p.frames, last + 1);
        EXPECT_EQ(p.total, 48);
        last = p.frames;
      });
  EXPECT_EQ(reports, 48);
  EXPECT_TRUE(summary.complete);
  EXPECT_FALSE(summary.interrupted);
  EXPECT_EQ(summary.stats.frames, 48);
  ASSERT_TRUE(summary.ate_rmse.has_value());
  EXPECT_EQ(summary.ate_frames, 48);
  // The oracle recovers the loop to 1 % of its length (a circle of radius 0.3 m), as SlamOracle's tests ask.
  EXPECT_LT(*summary.ate_rmse, 0.01 * 2 * M_PI * 0.3);
  for (const char* name : {"config.yaml", "trajectory.txt", "keyframes.txt", "stats.json", "trajectory.png"}) {
    EXPECT_TRUE(std::filesystem::exists(options.output / name)) << name;
  }
  // The keyframe images are the frames read again at the working resolution, not the 1/8 grid's colours.
  int64_t images = 0;
  for (const auto& entry : std::filesystem::directory_iterator(options.output / "keyframes")) {
    if (entry.path().extension() != ".png") continue;
    const cv::Mat image = cv::imread(entry.path().string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << entry.path();
    EXPECT_EQ(image.rows, short_loop().height) << entry.path();
    EXPECT_EQ(image.cols, short_loop().width) << entry.path();
    const int64_t index = std::stoll(entry.path().stem().string());
    const data::Frame frame = RenderedLoop(short_loop(), 48).read(index);
    const at::Tensor expected = frame.image.permute({1, 2, 0}).flip({2}).contiguous();  // RGB → BGR
    const at::Tensor found = at::from_blob(image.data, {image.rows, image.cols, 3}, at::kByte);
    EXPECT_TRUE(found.equal(expected)) << entry.path();
    ++images;
  }
  EXPECT_EQ(images, summary.stats.keyframes);
}

TEST(SlamRun, TheStopFlagEndsTheInputAndTheRunFinishesWithTheFramesSoFar) {
  at::set_num_threads(1);
  const auto dir = fslam::testing::make_temp_dir("slam_run_stop");
  SlamRunOptions options;
  options.slam = testing::small_grid_options();
  options.output = dir;
  FrameInput input(std::make_unique<RenderedLoop>(short_loop(), 48));
  std::atomic<bool> stop{false};
  const SlamRunSummary summary = run_slam(
      options, input, std::make_shared<OracleFlowSource>(),
      [&](const SlamProgress& p) {
        if (p.frames == 20) stop = true;
      },
      &stop);
  EXPECT_TRUE(summary.interrupted);
  EXPECT_EQ(summary.stats.frames, 20);
  EXPECT_TRUE(std::filesystem::exists(dir / "trajectory.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir / "config.yaml")) << "no config given, none written";
}

// DROID-SLAM's EuRoC protocol (test_euroc.py): track every second frame, then pose and evaluate all of them.
TEST(SlamRun, TracksEveryKthFrameAndPosesEveryFrame) {
  at::set_num_threads(1);
  const auto dir = fslam::testing::make_temp_dir("slam_run_stride");
  SlamRunOptions options;
  options.slam = testing::small_grid_options();
  options.slam.track_stride = 2;
  options.output = dir;
  options.plot = true;
  FrameInput input(std::make_unique<RenderedLoop>(short_loop(), 48));
  const SlamRunSummary summary = run_slam(options, input, std::make_shared<OracleFlowSource>());
  EXPECT_TRUE(summary.complete);
  EXPECT_EQ(summary.stats.frames, 48);
  EXPECT_EQ(summary.ate_frames, 48);
  ASSERT_TRUE(summary.ate_rmse.has_value());
  EXPECT_LT(*summary.ate_rmse, 0.01 * 2 * M_PI * 0.3);
  // The untracked frames need the final filler.
  options.slam.filler.mode = FillerMode::kOnline;
  FrameInput again(std::make_unique<RenderedLoop>(short_loop(), 8));
  try {
    run_slam(options, again, std::make_shared<OracleFlowSource>());
    ADD_FAILURE() << "track_stride 2 ran with the online filler";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find("slam.track_stride"), std::string::npos) << error.what();
  }
}

// filler.mode final keeps no encoding of a non-keyframe: finishing without a way to read the frames again is an
// error that says so (run_slam gives one for every sequence).
TEST(SlamRun, TheFinalFillerNeedsTheFramesAgain) {
  at::set_num_threads(1);
  SlamOptions options = testing::small_grid_options();
  options.filler.mode = FillerMode::kFinal;
  RenderedLoop loop(short_loop(), 24);
  SlamSystem system(options, std::make_shared<OracleFlowSource>(), loop.height(), loop.width());
  for (int64_t f = 0; f < loop.size(); ++f) system.track(loop.read(f));
  try {
    system.finish();
    ADD_FAILURE() << "the final filler ran without the frames";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find("final mode"), std::string::npos) << error.what();
  }
}

// The rendered loop with unreadable frames, as a reader reports a corrupt image: fslam::Error naming the file.
class LoopWithBadFrames : public RenderedLoop {
 public:
  LoopWithBadFrames(int64_t frames, std::vector<int64_t> bad) : RenderedLoop(short_loop(), frames), bad_(bad) {}
  data::Frame read(int64_t index) override {
    FSLAM_CHECK(std::find(bad_.begin(), bad_.end(), index) == bad_.end(), "rgb/", index, ".png: cannot decode");
    return RenderedLoop::read(index);
  }

 private:
  std::vector<int64_t> bad_;
};

// A frame that cannot be read is skipped with its error kept, and the run goes on; all frames bad is an error that
// names the first.
TEST(SlamRun, AnUnreadableFrameIsSkippedAndNamed) {
  at::set_num_threads(1);
  const auto dir = fslam::testing::make_temp_dir("slam_run_bad_frame");
  SlamRunOptions options;
  options.slam = testing::small_grid_options();
  options.output = dir / "run";
  FrameInput input(std::make_unique<LoopWithBadFrames>(48, std::vector<int64_t>{20}));
  const SlamRunSummary summary = run_slam(options, input, std::make_shared<OracleFlowSource>());
  EXPECT_TRUE(summary.complete);
  ASSERT_EQ(summary.skipped.size(), 1u);
  EXPECT_NE(summary.skipped[0].find("rgb/20.png: cannot decode"), std::string::npos) << summary.skipped[0];
  EXPECT_EQ(summary.stats.frames, 47);
  std::ifstream trajectory(options.output / "trajectory.txt");
  int64_t lines = 0;
  for (std::string line; std::getline(trajectory, line);) lines += !line.empty() && line[0] != '#';
  EXPECT_EQ(lines, 47);

  FrameInput none(std::make_unique<LoopWithBadFrames>(3, std::vector<int64_t>{0, 1, 2}));
  try {
    run_slam(options, none, std::make_shared<OracleFlowSource>());
    ADD_FAILURE() << "a run without one readable frame passed";
  } catch (const fslam::Error& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("no frames (3 could not be read, the first: rgb/0.png: cannot decode"), std::string::npos)
        << what;
  }
  std::filesystem::remove_all(dir);
}

TEST(SlamRun, AnInputWithoutFramesIsAnErrorNamingIt) {
  const auto dir = fslam::testing::make_temp_dir("slam_run_empty");
  SlamRunOptions options;
  options.output = dir;
  FrameInput input(std::make_unique<RenderedLoop>(short_loop(), 0));
  try {
    run_slam(options, input, std::make_shared<OracleFlowSource>());
    ADD_FAILURE() << "an empty input ran";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find("rendered loop: no frames"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace fslam::slam
