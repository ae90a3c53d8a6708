// The files of a SLAM run (slam_outputs.h) against the in-memory result they were written from.
#include "fslam/slam/slam_outputs.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fslam/io/npy.h"
#include "oracle_run.h"

namespace fslam::slam {
namespace {

using testing::LoopPathOptions;

TEST(SlamOutputs, EveryFrameInTheTrajectoryAndOneDepthPerKeyframe) {
  LoopPathOptions path;
  path.loop_frames = 30;
  const testing::OracleRun run = testing::run_oracle(path, testing::small_grid_options());
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "fslam_slam_outputs_test";
  std::filesystem::remove_all(dir);
  const SlamOutputFiles files = write_slam_outputs(dir, run.result);
  std::ifstream trajectory(dir / "trajectory.txt");
  std::string line;
  size_t lines = 0;
  while (std::getline(trajectory, line)) {
    std::istringstream fields(line);
    double t, v[7];
    ASSERT_TRUE(fields >> t >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6]) << line;
    // Camera→world: the position is the camera centre of the estimate's world→camera pose.
    const Eigen::Vector3d centre = testing::centre_of(run.result.frames[lines].cam_from_world);
    EXPECT_NEAR(v[0], centre.x(), 1e-6);
    EXPECT_NEAR(v[2], centre.z(), 1e-6);
    EXPECT_NEAR(t, run.result.frames[lines].timestamp, 1e-9);
    ++lines;
  }
  EXPECT_EQ(lines, run.result.frames.size());
  for (const SlamKeyframe& k : run.result.keyframes) {
    char stem[32];
    std::snprintf(stem, sizeof(stem), "%06lld", static_cast<long long>(k.frame_index));
    const at::Tensor disp = io::read_npy(dir / "depth" / (std::string(stem) + ".npy"));
    EXPECT_TRUE(at::equal(disp, k.disp));
    EXPECT_TRUE(std::filesystem::exists(dir / "depth" / (std::string(stem) + ".png")));
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "keyframes.txt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "stats.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "cloud.ply"));
  EXPECT_GT(files.cloud_points, 0);
  std::filesystem::remove_all(dir);
}

// tracking.csv: a row per tracked frame with the motion filter's value and the frame's fate, consistent with the
// run: the kept keyframes are the result's, the removed ones the stats' count, and each decision follows the
// threshold (the first frame is a keyframe without a measurement).
TEST(SlamOutputs, TrackingCsvRecordsEveryDecisionOfTheRun) {
  LoopPathOptions path;
  path.loop_frames = 30;
  const SlamOptions options = testing::small_grid_options();
  const testing::OracleRun run = testing::run_oracle(path, options);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "fslam_slam_tracking_test";
  std::filesystem::remove_all(dir);
  write_slam_outputs(dir, run.result);
  std::ifstream csv(dir / "tracking.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line, "frame_index,motion,keyframe,removed,redundancy_distance");
  size_t rows = 0, kept = 0, removed = 0, tests = 0;
  while (std::getline(csv, line)) {
    ASSERT_LT(rows, run.result.tracked.size());
    const TrackedFrame& f = run.result.tracked[rows];
    std::istringstream fields(line);
    std::string index, motion, keyframe, gone, distance;
    ASSERT_TRUE(std::getline(fields, index, ',') && std::getline(fields, motion, ',') &&
                std::getline(fields, keyframe, ',') && std::getline(fields, gone, ','))
        << line;
    std::getline(fields, distance);
    EXPECT_EQ(std::stoll(index), f.frame_index);
    EXPECT_NEAR(std::stod(motion), f.motion, 1e-6 * (1 + f.motion));
    EXPECT_EQ(keyframe == "1", f.keyframe);
    EXPECT_EQ(gone == "1", f.removed);
    EXPECT_EQ(distance.empty(), std::isnan(f.redundancy_distance)) << line;
    if (rows == 0) {
      EXPECT_TRUE(f.keyframe);
    } else {
      EXPECT_EQ(f.keyframe, f.motion > options.motion_thresh) << line;
    }
    EXPECT_TRUE(f.keyframe || !f.removed) << line;
    kept += f.keyframe && !f.removed;
    removed += f.removed;
    tests += !distance.empty();
    ++rows;
  }
  EXPECT_EQ(rows, run.result.tracked.size());
  EXPECT_EQ(static_cast<int64_t>(rows), run.frames_fed);
  EXPECT_EQ(kept, run.result.keyframes.size());
  EXPECT_EQ(static_cast<int64_t>(removed), run.result.stats.removed_keyframes);
  EXPECT_GT(tests, 0u);  // the frontend ran its redundancy test
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fslam::slam
