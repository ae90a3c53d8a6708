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
#include "fslam/slam/slam_session.h"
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
  for (const char* name :
       {"config.yaml", "trajectory.txt", "keyframes.txt", "stats.json", "tracking.csv", "trajectory.png"}) {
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

// filler.mode auto has one meaning: final where the frames can be read again after the run, online where not.
TEST(SlamSession, FillerModeAutoIsFinalWhereTheFramesCanBeReadAgain) {
  EXPECT_EQ(resolve_filler_mode(FillerMode::kAuto, true), FillerMode::kFinal);
  EXPECT_EQ(resolve_filler_mode(FillerMode::kAuto, false), FillerMode::kOnline);
  EXPECT_EQ(resolve_filler_mode(FillerMode::kOnline, true), FillerMode::kOnline);
  EXPECT_EQ(resolve_filler_mode(FillerMode::kFinal, true), FillerMode::kFinal);
  try {
    resolve_filler_mode(FillerMode::kFinal, false, "camera:0");
    ADD_FAILURE() << "filler.mode final accepted for a live stream";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find("camera:0: filler.mode final"), std::string::npos) << error.what();
  }
  const auto source = std::make_shared<OracleFlowSource>();
  EXPECT_EQ(SlamSession(testing::small_grid_options(), source, true).options().filler.mode, FillerMode::kFinal);
  EXPECT_EQ(SlamSession(testing::small_grid_options(), source, false).options().filler.mode, FillerMode::kOnline);
  SlamOptions stride = testing::small_grid_options();
  stride.track_stride = 3;
  EXPECT_THROW(SlamSession(stride, source, false, "camera:0"), fslam::Error);
}

// The session keeps the frames' ground truth as camera→world poses (each frame's camera centre, mapped into the
// camera by the frame's own world→camera pose, is the origin) and refuses a frame of another size than the first.
TEST(SlamSession, KeepsTheGroundTruthAndRefusesAFrameOfAnotherSize) {
  at::set_num_threads(1);
  RenderedLoop loop(short_loop(), 3);
  SlamSession session(testing::small_grid_options(), std::make_shared<OracleFlowSource>(), true, "rendered loop");
  for (int64_t f = 0; f < loop.size(); ++f) EXPECT_TRUE(session.add(loop.read(f)));
  EXPECT_EQ(session.frames(), 3);
  ASSERT_EQ(session.ground_truth().size(), 3u);
  for (int64_t f = 0; f < loop.size(); ++f) {
    const at::Tensor pose = loop.read(f).cam_from_world->to(at::kDouble).contiguous();
    const double* v = pose.data_ptr<double>();
    const Eigen::Quaterniond rotation(v[6], v[3], v[4], v[5]);
    const Eigen::Vector3d in_camera =
        rotation.normalized() * session.ground_truth().positions[f] + Eigen::Vector3d(v[0], v[1], v[2]);
    EXPECT_LT(in_camera.norm(), 1e-12) << f;
    EXPECT_EQ(session.ground_truth().stamps[f], loop.read(f).timestamp);
  }
  data::Frame smaller = loop.read(0);
  smaller.index = 3;
  smaller.image = smaller.image.slice(1, 0, smaller.height() - 8).contiguous();
  try {
    session.add(smaller);
    ADD_FAILURE() << "a frame of another size was tracked";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find("rendered loop: frame 3 is"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("but the run's first frame was"), std::string::npos) << error.what();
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
