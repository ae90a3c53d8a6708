// The tensor PLY writer: what base::read_ply (the map metrics' input) reads back, and the colour bytes.
#include "fslam/io/ply.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cstring>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::io {
namespace {

void expect_points_read_back(const std::filesystem::path& path, const at::Tensor& points) {
  const std::vector<Eigen::Vector3d> read = base::read_ply(path).points;
  ASSERT_EQ(static_cast<int64_t>(read.size()), points.size(0));
  const auto p = points.accessor<float, 2>();
  for (int64_t v = 0; v < points.size(0); ++v) {
    // Binary: the float itself; ASCII: 9 significant digits, the decimal nearest to it, which rounds back to it.
    for (int k = 0; k < 3; ++k) ASSERT_EQ(static_cast<float>(read[v][k]), p[v][k]) << "vertex " << v;
  }
}

TEST(Ply, BinaryWithColoursIsReadBackExactly) {
  const auto dir = testing::make_temp_dir("ply");
  at::manual_seed(0);
  const at::Tensor points = at::randn({257, 3}) * 10;
  const at::Tensor colors = at::randint(0, 256, {257, 3}, at::kByte);
  write_ply(dir / "cloud.ply", points, colors);
  expect_points_read_back(dir / "cloud.ply", points);

  // The colour bytes follow each vertex's 12 coordinate bytes.
  const std::string bytes = testing::read_file(dir / "cloud.ply");
  const std::string end = "end_header\n";
  const size_t body = bytes.find(end) + end.size();
  ASSERT_EQ(bytes.size() - body, 257u * 15);
  EXPECT_NE(bytes.find("property uchar red\nproperty uchar green\nproperty uchar blue\n"), std::string::npos);
  const auto c = colors.accessor<uint8_t, 2>();
  for (int64_t v = 0; v < 257; ++v) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(static_cast<uint8_t>(bytes[body + 15 * v + 12 + k]), c[v][k]) << "vertex " << v;
    }
  }
}

TEST(Ply, AsciiAndColourlessCloudsAreReadBackExactly) {
  const auto dir = testing::make_temp_dir("ply");
  at::manual_seed(1);
  const at::Tensor points = at::randn({50, 3}, at::kDouble) * 3;  // written as float32
  write_ply(dir / "ascii.ply", points, at::randint(0, 256, {50, 3}, at::kByte), PlyEncoding::kAscii);
  expect_points_read_back(dir / "ascii.ply", points.to(at::kFloat));
  write_ply(dir / "plain.ply", points);
  expect_points_read_back(dir / "plain.ply", points.to(at::kFloat));
  EXPECT_EQ(testing::read_file(dir / "plain.ply").find("uchar"), std::string::npos);
  write_ply(dir / "empty.ply", at::zeros({0, 3}));
  EXPECT_TRUE(base::read_ply(dir / "empty.ply").points.empty());
}

TEST(Ply, BadInputsAreErrors) {
  const auto dir = testing::make_temp_dir("ply");
  at::Tensor points = at::zeros({4, 3});
  points[2][1] = std::numeric_limits<float>::quiet_NaN();
  try {
    write_ply(dir / "nan.ply", points);
    ADD_FAILURE() << "no error";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find("vertex 2"), std::string::npos) << error.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "nan.ply"));
  EXPECT_THROW(write_ply(dir / "a.ply", at::zeros({4, 2})), fslam::Error);
  EXPECT_THROW(write_ply(dir / "a.ply", at::zeros({4, 3}), at::zeros({4, 3})), fslam::Error);  // float colours
  EXPECT_THROW(write_ply(dir / "a.ply", at::zeros({4, 3}), at::zeros({3, 3}, at::kByte)), fslam::Error);
}

}  // namespace
}  // namespace fslam::io
