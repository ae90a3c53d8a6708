// The files of a SLAM run (slam_outputs.h) against the in-memory result they were written from.
#include "fslam/slam/slam_outputs.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace fslam::slam
