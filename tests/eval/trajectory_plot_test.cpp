#include "fslam/eval/trajectory_plot.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "base_test_support.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

using base::testing::make_temp_dir;
using base::testing::trajectories_dir;

TEST(TrajectoryPlot, WritesAPngWithGreyReferenceAndColouredEstimate) {
  const auto dir = make_temp_dir("plot");
  const AteResult r = compute_ate(base::read_trajectory(trajectories_dir() / "freiburg1_xyz-groundtruth.txt"),
                                  base::read_trajectory(trajectories_dir() / "freiburg1_xyz-rgbdslam.txt"));
  TrajectoryPlotOptions options;
  options.width = 640;
  options.height = 480;
  const TrajectoryPlotInfo info = write_trajectory_plot(r, dir / "ate.png", options);
  const cv::Mat image = cv::imread((dir / "ate.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 640);
  EXPECT_EQ(image.rows, 480);
  // The two axes along which the reference extends most are shown.
  EXPECT_NE(info.axes[0], info.axes[1]);
  // Inside the plot area: the grey reference and strongly coloured (red-ish and blue-ish) estimate pixels.
  int grey = 0, red = 0, blue = 0;
  for (int y = 50; y < 480 - 60; ++y) {
    for (int x = 80; x < 640 - 130; ++x) {
      const cv::Vec3b c = image.at<cv::Vec3b>(y, x);
      if (c[0] == 150 && c[1] == 150 && c[2] == 150) ++grey;
      if (c[2] > 200 && c[0] < 80) ++red;
      if (c[0] > 200 && c[2] < 80) ++blue;
    }
  }
  EXPECT_GT(grey, 100);
  EXPECT_GT(red, 5);
  EXPECT_GT(blue, 5);
  EXPECT_THROW(write_trajectory_plot(r, dir / "missing_dir" / "x.png", options), Error);
  options.width = 10;
  EXPECT_THROW(write_trajectory_plot(r, dir / "small.png", options), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fslam::eval
