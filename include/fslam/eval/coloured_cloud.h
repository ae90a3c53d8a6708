// Coloured point clouds as PLY files: float x, y, z and uchar red, green, blue per vertex.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace fslam::eval {

struct ColouredCloud {
  std::vector<Eigen::Vector3f> points;          // world frame
  std::vector<std::array<uint8_t, 3>> colours;  // RGB, one per point (grey 128 when the file has none)
};

// A PLY file's vertices: x, y, z (float or double) and, when present, uchar red, green, blue; binary little-endian
// or ASCII (what io::write_ply and COLMAP write). Other vertex properties are skipped; errors name the file.
ColouredCloud read_coloured_ply(const std::filesystem::path& path);

// Binary little-endian, float x y z + uchar red green blue, written atomically.
void write_coloured_ply(const std::filesystem::path& path, const ColouredCloud& cloud);

}  // namespace fslam::eval
