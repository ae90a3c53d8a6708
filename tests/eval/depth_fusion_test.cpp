#include "fslam/eval/depth_fusion.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "base_test_support.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"
#include "seven_scenes_test_support.h"

namespace fslam::eval {
namespace {

using base::testing::make_temp_dir;
using base::testing::write_file;
namespace fs = std::filesystem;

TEST(DepthFusion, VoxelDownsampleKeepsOneCentroidPerVoxel) {
  const std::vector<Eigen::Vector3d> points = {
      {0.01, 0.02, 0.03}, {0.05, 0.06, 0.07}, {0.15, 0.0, 0.0}, {-0.01, 0.0, 0.0}};
  const std::vector<Eigen::Vector3d> out = voxel_downsample(points, 0.1);
  ASSERT_EQ(out.size(), 3u);  // voxels (-1,0,0), (0,0,0), (1,0,0), in index order
  EXPECT_TRUE(out[0].isApprox(Eigen::Vector3d(-0.01, 0, 0)));
  EXPECT_TRUE(out[1].isApprox(Eigen::Vector3d(0.03, 0.04, 0.05)));
  EXPECT_TRUE(out[2].isApprox(Eigen::Vector3d(0.15, 0, 0)));
  EXPECT_THROW(voxel_downsample(points, 0.0), Error);
}

TEST(DepthFusion, SevenScenesDepthLandsOnTheWall) {
  const fs::path dir = make_temp_dir("fusion") / "seq-01";
  testing::write_seven_scenes_sequence(dir, 12, {0, 5, 10});
  // Invalid pixels (0 and 65535) of frame 5 are skipped.
  cv::Mat depth(480, 640, CV_16UC1, cv::Scalar(2000));
  depth.rowRange(0, 240).setTo(0);
  depth.rowRange(240, 244).setTo(65535);
  cv::imwrite((dir / "frame-000005.depth.png").string(), depth);
  DepthFusionOptions o;
  o.frame_stride = 1;
  o.pixel_stride = 4;
  o.voxel_size = 0;
  const std::vector<Eigen::Vector3d> all = fuse_7scenes_depth(dir, o);
  const std::size_t per_frame = 160 * 120;
  ASSERT_EQ(all.size(), 2 * per_frame + per_frame / 2 - 160);
  const std::vector<Eigen::Vector3d> expected = testing::seven_scenes_wall_points(0, 4);
  for (std::size_t i = 0; i < per_frame; ++i) EXPECT_LT((all[i] - expected[i]).norm(), 1e-12);
  for (const auto& p : all) EXPECT_NEAR(p.z(), 2.0, 1e-12);
  // Every second depth map; a max depth below the wall leaves nothing (an error).
  o.frame_stride = 2;
  EXPECT_EQ(fuse_7scenes_depth(dir, o).size(), 2 * per_frame);
  o.voxel_size = 0.05;
  const std::size_t voxels = fuse_7scenes_depth(dir, o).size();
  EXPECT_GT(voxels, 100u);
  EXPECT_LT(voxels, per_frame);
  o.max_depth = 1.5;
  EXPECT_THROW(fuse_7scenes_depth(dir, o), Error);
  EXPECT_THROW(fuse_7scenes_depth(dir.parent_path() / "nowhere"), Error);
  fs::remove_all(dir.parent_path());
}

TEST(SevenScenesTrajectory, StampsAreFrameIndexOverFrameRate) {
  const fs::path dir = make_temp_dir("7scenes_traj") / "seq-01";
  testing::write_seven_scenes_sequence(dir, 5, {});
  base::Trajectory t = base::read_7scenes_trajectory(dir, 30.0);
  ASSERT_EQ(t.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_DOUBLE_EQ(t.stamps[static_cast<std::size_t>(k)], k / 30.0);
    const Eigen::Matrix4d m = testing::seven_scenes_pose(k);
    EXPECT_LT((t.matrix(static_cast<std::size_t>(k)) - m).norm(), 1e-12);
  }
  // With colour images, frame k is the k-th image: a frame without a pose keeps its index.
  for (int k = 0; k < 6; ++k) write_file(dir / (testing::frame_stem(k) + ".color.png"), "");
  fs::remove(dir / "frame-000002.pose.txt");
  t = base::read_7scenes_trajectory(dir, 10.0);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t.stamps[2], 0.3);
  EXPECT_DOUBLE_EQ(t.positions[2].x(), 0.3);
  // Bad files name the file.
  write_file(dir / "frame-000001.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 x\n0 0 0 1\n");
  try {
    base::read_7scenes_trajectory(dir);
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame-000001.pose.txt:3"), std::string::npos) << e.what();
  }
  write_file(dir / "frame-000001.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  EXPECT_THROW(base::read_7scenes_trajectory(dir), Error);
  EXPECT_THROW(base::read_7scenes_trajectory(dir, 0.0), Error);
  fs::remove_all(dir.parent_path());
}

}  // namespace
}  // namespace fslam::eval
