// PLY point clouds for the map metrics: the vertex positions of an ASCII or binary (little/big endian) PLY file.
//
// Any scalar vertex properties are accepted (char … double, int8 … float64); x, y, z are required and read as
// float64, the others (colours, normals) skipped. Faces and other elements after the vertices are ignored. Errors
// name the file and, for the header, the line.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <vector>

namespace fslam::eval {

std::vector<Eigen::Vector3d> read_ply_points(const std::filesystem::path& path);

// Binary little-endian PLY with float x, y, z (ascii = true: ASCII with 17 significant digits).
void write_ply_points(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& points,
                      bool ascii = false);

}  // namespace fslam::eval
