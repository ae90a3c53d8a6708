#include "fslam/eval/point_cloud_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>

#include "base_test_support.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

using base::testing::make_temp_dir;
using base::testing::write_file;

TEST(PointCloudIo, AsciiAndBinaryRoundTrip) {
  const auto dir = make_temp_dir("ply");
  const std::vector<Eigen::Vector3d> points = {{0.1, -2.5, 3.0}, {1.0 / 3.0, 0.0, -7.25}, {1e3, 2e-3, 5.5}};
  write_ply_points(dir / "a.ply", points, /*ascii=*/true);
  const auto ascii = read_ply_points(dir / "a.ply");
  ASSERT_EQ(ascii.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(ascii[i], points[i]);
  write_ply_points(dir / "b.ply", points);
  const auto binary = read_ply_points(dir / "b.ply");
  ASSERT_EQ(binary.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(binary[i], points[i].cast<float>().cast<double>());
  std::filesystem::remove_all(dir);
}

TEST(PointCloudIo, ReadsBinaryWithColoursAndBigEndianDoubles) {
  const auto dir = make_temp_dir("ply_props");
  {
    std::ofstream out(dir / "rgb.ply", std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\ncomment made by hand\nelement vertex 2\n"
           "property uchar red\nproperty float x\nproperty float y\nproperty float z\nproperty uchar green\n"
           "element face 0\nproperty list uchar int vertex_indices\nend_header\n";
    for (int v = 0; v < 2; ++v) {
      const std::uint8_t red = 200;
      const float xyz[3] = {1.5f * v, -2.0f, 0.25f};
      out.write(reinterpret_cast<const char*>(&red), 1);
      out.write(reinterpret_cast<const char*>(xyz), 12);
      out.write(reinterpret_cast<const char*>(&red), 1);
    }
  }
  const auto rgb = read_ply_points(dir / "rgb.ply");
  ASSERT_EQ(rgb.size(), 2u);
  EXPECT_EQ(rgb[1], Eigen::Vector3d(1.5, -2.0, 0.25));
  {
    std::ofstream out(dir / "be.ply", std::ios::binary);
    out << "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
           "property double z\nend_header\n";
    for (double value : {0.1, 0.2, -0.3}) {
      char bytes[8];
      std::memcpy(bytes, &value, 8);
      std::reverse(bytes, bytes + 8);  // the test host is little endian (x86-64)
      out.write(bytes, 8);
    }
  }
  EXPECT_EQ(read_ply_points(dir / "be.ply")[0], Eigen::Vector3d(0.1, 0.2, -0.3));
  std::filesystem::remove_all(dir);
}

TEST(PointCloudIo, BadFilesAreErrorsNamingTheFile) {
  const auto dir = make_temp_dir("ply_bad");
  write_file(dir / "not.ply", "hello\n");
  write_file(dir / "noz.ply",
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n");
  write_file(dir / "short.ply",
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n1 2 3\n");
  write_file(dir / "fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n");
  for (const char* name : {"not.ply", "noz.ply", "short.ply", "fmt.ply", "missing.ply"}) {
    try {
      read_ply_points(dir / name);
      ADD_FAILURE() << name << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

// Found by tests/fuzz (ply target): a vertex count the file cannot hold ("-1" read as 2^64 - 1, or just large) was
// reserved before the data was read, which asks for more memory than the machine has.
TEST(PointCloudIo, AVertexCountBeyondTheFileIsAnErrorBeforeAnyAllocation) {
  const auto dir = make_temp_dir("ply_huge_count");
  const std::string xyz = "property float x\nproperty float y\nproperty float z\nend_header\n";
  write_file(dir / "negative.ply", "ply\nformat ascii 1.0\nelement vertex -1\n" + xyz + "1 2 3\n");
  write_file(dir / "huge_binary.ply",
             "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n" + xyz + std::string(12, '\0'));
  write_file(dir / "huge_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + "1 2 3\n");
  for (const char* name : {"negative.ply", "huge_binary.ply", "huge_ascii.ply"}) {
    EXPECT_THROW(read_ply_points(dir / name), Error) << name;
  }
  // A last vertex without a newline still fits.
  write_file(dir / "no_newline.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + "1 2 3\n4 5 6");
  EXPECT_EQ(read_ply_points(dir / "no_newline.ply").size(), 2u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fslam::eval
