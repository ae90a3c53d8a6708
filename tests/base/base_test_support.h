// Test helpers of the layers that build without LibTorch (base, eval): the torch-free part of tests/support
// (test_files.h) and a few of their own.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "test_files.h"

namespace fslam::base::testing {

using fslam::testing::make_temp_dir;
using fslam::testing::read_file;
using fslam::testing::shared_data_dir;

inline std::filesystem::path trajectories_dir() {
  return shared_data_dir() / "trajectories";
}

inline std::filesystem::path write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  return path;
}

}  // namespace fslam::base::testing
