// The run folder's layout (base/run_folder.h): the names every writer and reader share, and keyframes/cameras.txt.
#include "fslam/base/run_folder.h"

#include <gtest/gtest.h>

#include "base_test_support.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

namespace fs = std::filesystem;

TEST(RunFolder, NamesEveryFileOfTheRun) {
  const RunFolder folder("/runs/a");
  EXPECT_EQ(folder.config(), fs::path("/runs/a/config.yaml"));
  EXPECT_EQ(folder.trajectory(), fs::path("/runs/a/trajectory.txt"));
  EXPECT_EQ(folder.keyframe_poses(), fs::path("/runs/a/keyframes.txt"));
  EXPECT_EQ(folder.cloud(), fs::path("/runs/a/cloud.ply"));
  EXPECT_EQ(folder.stats(), fs::path("/runs/a/stats.json"));
  EXPECT_EQ(folder.tracking(), fs::path("/runs/a/tracking.csv"));
  EXPECT_EQ(folder.cameras(), fs::path("/runs/a/keyframes/cameras.txt"));
  EXPECT_EQ(folder.inverse_depth(7), fs::path("/runs/a/depth/000007.npy"));
  EXPECT_EQ(folder.depth_image(7), fs::path("/runs/a/depth/000007.png"));
  EXPECT_EQ(folder.keyframe_image(1234567), fs::path("/runs/a/keyframes/1234567.png"));
  EXPECT_EQ(folder.trajectory_plot(), fs::path("/runs/a/trajectory.png"));
  EXPECT_EQ(folder.viewer_page(), fs::path("/runs/a/viewer.html"));
}

TEST(RunFolder, PrepareMakesTheSubfolders) {
  const RunFolder folder(testing::make_temp_dir("run_folder") / "run");
  folder.prepare();
  EXPECT_TRUE(fs::is_directory(folder.depth_dir()));
  EXPECT_TRUE(fs::is_directory(folder.keyframe_dir()));
  folder.prepare();  // again: nothing to do, no error
  const RunFolder blocked(testing::write_file(testing::make_temp_dir("run_folder") / "file", "x"));
  EXPECT_THROW(blocked.prepare(), Error);
}

TEST(RunFolder, KeyframeCamerasRoundTripAtNineDigits) {
  const std::vector<KeyframeCamera> cameras{{0, 320.5, 321.25, 159.5, 119.5, 320, 240},
                                            {42, 1.0 / 3.0, 2.0 / 3.0, 0.125, 7.0, 8, 16}};
  const std::string text = format_keyframe_cameras(cameras);
  EXPECT_EQ(text.substr(0, text.find('\n')), "0 320.5 321.25 159.5 119.5 320 240");
  const fs::path path = testing::write_file(testing::make_temp_dir("run_folder") / "cameras.txt", text + "\n");
  const std::vector<KeyframeCamera> read = read_keyframe_cameras(path);  // the blank last line is skipped
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[1].frame_index, 42);
  EXPECT_NEAR(read[1].fx, 1.0 / 3.0, 1e-9);
  EXPECT_NEAR(read[1].fy, 2.0 / 3.0, 1e-9);
  EXPECT_EQ(read[1].cx, 0.125);
  EXPECT_EQ(read[1].width, 8);
  EXPECT_EQ(read[1].height, 16);
}

TEST(RunFolder, MalformedCameraLinesNameFileAndLine) {
  const fs::path dir = testing::make_temp_dir("run_folder");
  auto error_of = [&](const std::string& text) {
    try {
      read_keyframe_cameras(testing::write_file(dir / "cameras.txt", text));
    } catch (const Error& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  const std::string short_line = error_of("0 1 1 1 1 8 8\n3 1 2 3\n");
  EXPECT_NE(short_line.find("cameras.txt:2: expected 'frame_index fx fy cx cy width height'"), std::string::npos)
      << short_line;
  EXPECT_NE(error_of("0 1 1 1 1 8 8 9\n").find("cameras.txt:1"), std::string::npos);  // an extra field
  EXPECT_NE(error_of("0 0 1 1 1 8 8\n").find("must be positive"), std::string::npos);
  EXPECT_NE(error_of("0 1 1 1 1 8 -8\n").find("must be positive"), std::string::npos);
  EXPECT_THROW(read_keyframe_cameras(dir / "missing.txt"), Error);
}

}  // namespace
}  // namespace fslam::base
