#include "fslam/io/depth_image.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::io {
namespace {

// The inferno colour of gray level `level`, straight from OpenCV, as RGB.
cv::Vec3b inferno_rgb(int level) {
  cv::Mat gray(1, 1, CV_8UC1, cv::Scalar(level)), bgr;
  cv::applyColorMap(gray, bgr, cv::COLORMAP_INFERNO);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return {c[2], c[1], c[0]};
}

TEST(DepthImage, FullRangeMapsLinearlyOntoTheColourMap) {
  // 0, 1/255, ..., 1 over a 16×16 image (values 0..255 / 255): with percentiles 0 and 100, pixel k gets level k.
  const at::Tensor disps = (at::arange(256, at::kFloat) / 255).view({16, 16});
  DepthColorOptions options;
  options.low_percentile = 0;
  options.high_percentile = 100;
  const at::Tensor rgb = colorize_inverse_depth(disps, options);
  ASSERT_EQ(rgb.sizes(), (at::IntArrayRef{16, 16, 3}));
  const auto a = rgb.accessor<uint8_t, 3>();
  for (int k = 0; k < 256; ++k) {
    const cv::Vec3b expected = inferno_rgb(k);
    for (int c = 0; c < 3; ++c) ASSERT_EQ(a[k / 16][k % 16][c], expected[c]) << "level " << k;
  }
}

TEST(DepthImage, PercentilesIgnoreOutliersAndNonFiniteValuesAreBlack) {
  at::Tensor disps = (at::arange(100, at::kFloat) / 99).view({10, 10}).clone();
  disps[0][0] = 1e6;  // one outlier
  disps[9][9] = std::numeric_limits<float>::quiet_NaN();
  const at::Tensor rgb = colorize_inverse_depth(disps);  // 2 / 98 percentiles
  const auto a = rgb.accessor<uint8_t, 3>();
  // Without the robust range every finite pixel but the outlier would take the dark end's colour.
  const cv::Vec3b bright = inferno_rgb(255), dark = inferno_rgb(0);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(a[0][0][c], bright[c]);  // clamped at the top
    EXPECT_EQ(a[0][1][c], dark[c]);    // 1/99 lies below the 2nd percentile
    EXPECT_EQ(a[9][9][c], 0);          // NaN
  }
  EXPECT_EQ(a[9][8][0], bright[0]);  // 98/99 lies above the 98th percentile
  const cv::Vec3b middle = inferno_rgb(128);
  const at::Tensor constant = colorize_inverse_depth(at::full({3, 4}, 0.5));
  for (int c = 0; c < 3; ++c) EXPECT_EQ(constant[1][2][c].item<int>(), middle[c]);
}

TEST(DepthImage, PngHasTheMapsSizeAndColours) {
  const auto dir = testing::make_temp_dir("depth_png");
  at::manual_seed(0);
  const at::Tensor disps = at::rand({48, 64}, at::kDouble) + 0.1;
  write_inverse_depth_png(dir / "kf_000001.png", disps);
  const cv::Mat bgr = cv::imread((dir / "kf_000001.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(bgr.empty());
  EXPECT_EQ(bgr.rows, 48);
  EXPECT_EQ(bgr.cols, 64);
  const at::Tensor rgb = colorize_inverse_depth(disps);
  const auto a = rgb.accessor<uint8_t, 3>();
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const cv::Vec3b c = bgr.at<cv::Vec3b>(y, x);
      ASSERT_EQ(a[y][x][0], c[2]);
      ASSERT_EQ(a[y][x][1], c[1]);
      ASSERT_EQ(a[y][x][2], c[0]);
    }
  }
  EXPECT_THROW(write_inverse_depth_png(dir / "bad.png", at::zeros({2, 3, 4})), fslam::Error);
  EXPECT_THROW(colorize_inverse_depth(disps, DepthColorOptions{50, 40}), fslam::Error);
}

}  // namespace
}  // namespace fslam::io
