// Private: whitespace/comma separated text tables with errors that name the file and line.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace fslam::data {

struct TableRow {
  int line = 0;                     // 1-based line number in the file
  std::vector<std::string> fields;
};

// Reads the non-empty lines not starting with '#' (after leading spaces), split at spaces, tabs and commas.
// `min_fields` > 0: a row with fewer fields is an error "<file>:<line>: expected at least N fields".
std::vector<TableRow> read_table(const std::filesystem::path& path, size_t min_fields);

// The field as a number; "<file>:<line>: field <k> is not a number: '<text>'" otherwise.
double parse_double(const std::filesystem::path& path, const TableRow& row, size_t k);

// Rigid transforms [tx ty tz qx qy qz qw]: inverse, composition a·b, from a row-major 4×4 / 3×4 matrix.
using Pose7 = std::array<double, 7>;
Pose7 invert_pose(const Pose7& pose);
Pose7 compose_poses(const Pose7& a, const Pose7& b);
Pose7 pose_from_matrix(const double* rows, const std::filesystem::path& path, int line);
// Normalises the quaternion; a zero or non-finite one is an error naming the file and line.
Pose7 checked_pose(Pose7 pose, const std::filesystem::path& path, int line);

}  // namespace fslam::data
