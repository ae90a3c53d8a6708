#include "fslam/data/live_stream.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/videoio.hpp>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::data {
namespace {

namespace fs = std::filesystem;

TEST(LiveStream, RecognisesCamerasAndUrls) {
  EXPECT_TRUE(is_live_source("camera:0"));
  EXPECT_TRUE(is_live_source("camera:12"));
  EXPECT_TRUE(is_live_source("rtsp://192.168.1.2:554/stream"));
  EXPECT_TRUE(is_live_source("http://host/video.mjpg"));
  EXPECT_FALSE(is_live_source("camera:"));
  EXPECT_FALSE(is_live_source("camera:x"));
  EXPECT_FALSE(is_live_source("data/tum/rgbd_dataset_freiburg1_xyz"));
  EXPECT_FALSE(is_live_source("clip.mp4"));
}

// A video file opened as a stream: frames in order until its end, start/stride/max_frames applied, the working
// resolution and its intrinsics as the sequence readers give them.
TEST(LiveStream, ReadsFramesInOrderUntilTheEnd) {
  const fs::path root = testing::make_temp_dir("live");
  cv::VideoWriter writer((root / "clip.avi").string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0,
                         cv::Size(320, 240));
  ASSERT_TRUE(writer.isOpened());
  for (int i = 0; i < 8; ++i) writer.write(cv::Mat(240, 320, CV_8UC3, cv::Scalar(25 * i, 20, 200)));
  writer.release();
  std::ofstream(root / "calib.txt") << "300 310 159.5 119.5\n";
  ReaderOptions options;
  options.height = 120;
  options.width = 160;
  options.start = 1;
  options.stride = 2;
  LiveStream stream((root / "clip.avi").string(), root / "calib.txt", options);
  EXPECT_EQ(stream.height(), 120);
  EXPECT_EQ(stream.width(), 160);
  EXPECT_EQ(stream.intrinsics(), (std::array<double, 4>{150, 155, 79.5, 59.5}));
  std::vector<int64_t> raw;
  while (std::optional<Frame> frame = stream.next()) {
    EXPECT_EQ(frame->index, static_cast<int64_t>(raw.size()));
    EXPECT_EQ(frame->image.sizes(), at::IntArrayRef({3, 120, 160}));
    EXPECT_NEAR(frame->timestamp, frame->source_index / 10.0, 1e-9);  // a file: index / the container's fps
    // Blue = 25·i (JPEG-compressed): the frame is the one the index says.
    EXPECT_NEAR(frame->image[2].to(at::kFloat).mean().item<double>(), 25.0 * frame->source_index, 6.0);
    raw.push_back(frame->source_index);
  }
  EXPECT_EQ(raw, (std::vector<int64_t>{1, 3, 5, 7}));
  EXPECT_FALSE(stream.next());  // stays ended

  options.max_frames = 2;
  LiveStream limited((root / "clip.avi").string(), root / "calib.txt", options);
  EXPECT_TRUE(limited.next());
  EXPECT_TRUE(limited.next());
  EXPECT_FALSE(limited.next());
}

TEST(LiveStream, SourcesThatCannotBeOpenedAreNamed) {
  const fs::path root = testing::make_temp_dir("live_errors");
  std::ofstream(root / "calib.txt") << "300 310 159.5 119.5\n";
  try {
    LiveStream stream("camera:97", root / "calib.txt");
    FAIL() << "camera 97 opened";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("camera:97: cannot open camera 97"), std::string::npos) << error.what();
  }
  EXPECT_THROW(LiveStream((root / "missing.avi").string(), root / "calib.txt"), Error);
  ReaderOptions depth;
  depth.load_depth = true;
  EXPECT_THROW(LiveStream("camera:97", root / "calib.txt", depth), Error);
}

}  // namespace
}  // namespace fslam::data
