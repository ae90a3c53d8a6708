// Test helpers of the layers that build without LibTorch (base, eval), hence without tests/support.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace fslam::base::testing {

// Same rule as fslam::testing::shared_data_dir(): $FSLAM_SHARED_DIR/data, else ../shared/data beside the sources.
inline std::filesystem::path shared_data_dir() {
  if (const char* shared = std::getenv("FSLAM_SHARED_DIR")) return std::filesystem::path(shared) / "data";
  const char* source = std::getenv("FSLAM_SOURCE_DIR");
  const std::filesystem::path root = source ? std::filesystem::path(source) : std::filesystem::current_path();
  return root.parent_path() / "shared" / "data";
}

inline std::filesystem::path trajectories_dir() {
  return shared_data_dir() / "trajectories";
}

// A fresh directory unique to the running test.
inline std::filesystem::path make_temp_dir(const std::string& name) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string tag = name;
  if (info != nullptr) tag += std::string("_") + info->test_suite_name() + "_" + info->name();
  for (char& c : tag) {
    if (c == '/') c = '_';
  }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("fslam_plain_test_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::filesystem::path write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  return path;
}

}  // namespace fslam::base::testing
