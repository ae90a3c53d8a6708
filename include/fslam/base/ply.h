// PLY point clouds (Stanford's format), the one reader and writer of the tree: `fslam slam`'s cloud.ply, the
// ground-truth clouds of `fslam synth`, the map metrics' inputs, `fslam export-map` and the viewer page.
//
// The reader takes the vertex element of any PLY file: ASCII, binary little or big endian, x, y, z of any scalar
// type (kept as float64), red, green, blue when all three are present (uchar), every other property (normals,
// alpha, ...) skipped, elements after the vertices ignored. The writer writes what COLMAP and Open3D read: x, y, z as
// float (or double), uchar red, green, blue when the cloud has colours. Errors name the file and, in the header,
// the line.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace fslam::base {

struct PointCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<uint8_t, 3>> colours;  // RGB, one per point, or empty for a cloud without colour

  bool has_colours() const { return !colours.empty(); }
};

enum class PlyEncoding { kBinaryLittleEndian, kAscii };
enum class PlyScalar { kFloat, kDouble };  // the type the positions are written as

// Throws fslam::Error naming the file when it cannot be read, is not PLY, lacks x, y or z, announces more vertices
// than its bytes hold, has non-uchar colours or a non-finite vertex.
PointCloud read_ply(const std::filesystem::path& path);

// Written atomically (temporary file + rename). ASCII writes 9 significant digits for float (17 for double): enough
// for every value to read back exactly. Throws fslam::Error for a colour count other than 0 or the point count, a
// non-finite vertex (naming it) or an unwritable path.
void write_ply(const std::filesystem::path& path, const PointCloud& cloud,
               PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian, PlyScalar scalar = PlyScalar::kFloat);

}  // namespace fslam::base
