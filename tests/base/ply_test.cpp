#include "fslam/base/ply.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "base_test_support.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

using testing::make_temp_dir;
using testing::write_file;

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Ply, EveryEncodingAndScalarRoundTrips) {
  const auto dir = make_temp_dir("ply");
  PointCloud cloud;
  cloud.points = {{0.1, -2.5, 3.0}, {1.0 / 3.0, 0.0, -7.25}, {1e3, 2e-3, 5.5}};
  for (const PlyEncoding encoding : {PlyEncoding::kAscii, PlyEncoding::kBinaryLittleEndian}) {
    write_ply(dir / "double.ply", cloud, encoding, PlyScalar::kDouble);
    const PointCloud exact = read_ply(dir / "double.ply");
    ASSERT_EQ(exact.points.size(), 3u);
    EXPECT_FALSE(exact.has_colours());
    for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(exact.points[i], cloud.points[i]);
    write_ply(dir / "float.ply", cloud, encoding);
    const PointCloud rounded = read_ply(dir / "float.ply");
    ASSERT_EQ(rounded.points.size(), 3u);
    // Binary: the float itself; ASCII: its 9 significant digits, which read back as the same float.
    for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(rounded.points[i].cast<float>(), cloud.points[i].cast<float>());
  }
  cloud.colours = {{255, 0, 7}, {0, 128, 1}, {10, 20, 30}};
  for (const PlyEncoding encoding : {PlyEncoding::kAscii, PlyEncoding::kBinaryLittleEndian}) {
    write_ply(dir / "rgb.ply", cloud, encoding);
    const PointCloud rgb = read_ply(dir / "rgb.ply");
    EXPECT_EQ(rgb.colours, cloud.colours);
  }
  // The layout COLMAP and Open3D read: float x y z, uchar red green blue, 15 bytes per vertex.
  const std::string bytes = file_bytes(dir / "rgb.ply");
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment written by fslam\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "end_header\n";
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  EXPECT_EQ(bytes.size(), header.size() + 3 * 15);
  std::filesystem::remove_all(dir);
}

TEST(Ply, WritingBadCloudsIsAnErrorNamingTheVertex) {
  const auto dir = make_temp_dir("ply_write");
  PointCloud cloud;
  cloud.points = {{0, 0, 0}, {1, NAN, 0}};
  try {
    write_ply(dir / "nan.ply", cloud);
    ADD_FAILURE() << "a NaN vertex was written";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 1 is not finite"), std::string::npos) << e.what();
  }
  cloud.points = {{0, 0, 0}, {1e300, 0, 0}};  // finite as double, infinite as float
  EXPECT_THROW(write_ply(dir / "overflow.ply", cloud), Error);
  EXPECT_NO_THROW(write_ply(dir / "overflow.ply", cloud, PlyEncoding::kAscii, PlyScalar::kDouble));
  cloud.colours = {{1, 2, 3}};
  EXPECT_THROW(write_ply(dir / "colours.ply", cloud, PlyEncoding::kAscii, PlyScalar::kDouble), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "nan.ply"));
  std::filesystem::remove_all(dir);
}

TEST(Ply, ReadsBinaryWithColoursAndBigEndianDoubles) {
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
  const PointCloud rgb = read_ply(dir / "rgb.ply");
  ASSERT_EQ(rgb.points.size(), 2u);
  EXPECT_EQ(rgb.points[1], Eigen::Vector3d(1.5, -2.0, 0.25));
  EXPECT_FALSE(rgb.has_colours());  // red and green only: no colours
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
  EXPECT_EQ(read_ply(dir / "be.ply").points[0], Eigen::Vector3d(0.1, 0.2, -0.3));
  std::filesystem::remove_all(dir);
}

TEST(Ply, BadFilesAreErrorsNamingTheFile) {
  const auto dir = make_temp_dir("ply_bad");
  write_file(dir / "not.ply", "hello\n");
  write_file(dir / "noz.ply",
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n");
  write_file(dir / "short.ply",
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n1 2 3\n");
  write_file(dir / "fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n");
  write_file(dir / "ushort_red.ply",
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
             "property ushort red\nproperty uchar green\nproperty uchar blue\nend_header\n1 2 3 300 0 0\n");
  for (const char* name : {"not.ply", "noz.ply", "short.ply", "fmt.ply", "ushort_red.ply", "missing.ply"}) {
    try {
      read_ply(dir / name);
      ADD_FAILURE() << name << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

// Found by tests/fuzz (ply target): a vertex count the file cannot hold ("-1" read as 2^64 - 1, or just large) was
// reserved before the data was read, which asks for more memory than the machine has.
TEST(Ply, AVertexCountBeyondTheFileIsAnErrorBeforeAnyAllocation) {
  const auto dir = make_temp_dir("ply_huge_count");
  const std::string xyz = "property float x\nproperty float y\nproperty float z\nend_header\n";
  write_file(dir / "negative.ply", "ply\nformat ascii 1.0\nelement vertex -1\n" + xyz + "1 2 3\n");
  write_file(dir / "huge_binary.ply",
             "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n" + xyz + std::string(12, '\0'));
  write_file(dir / "huge_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + "1 2 3\n");
  for (const char* name : {"negative.ply", "huge_binary.ply", "huge_ascii.ply"}) {
    EXPECT_THROW(read_ply(dir / name), Error) << name;
  }
  // A last vertex without a newline still fits.
  write_file(dir / "no_newline.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + "1 2 3\n4 5 6");
  EXPECT_EQ(read_ply(dir / "no_newline.ply").points.size(), 2u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fslam::base
