#include "test_files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>
#include <utility>
#include <vector>

namespace fslam::testing {
namespace {

// Removes the directories a test made with make_temp_dir when that test ends without failing; a failed test's
// directories stay for debugging.
class TempDirCleaner : public ::testing::EmptyTestEventListener {
 public:
  void add(std::filesystem::path dir) { dirs_.push_back(std::move(dir)); }
  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (!info.result()->Failed()) {
      for (const std::filesystem::path& dir : dirs_) {
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
      }
    }
    dirs_.clear();
  }

 private:
  std::vector<std::filesystem::path> dirs_;
};

TempDirCleaner& temp_dir_cleaner() {
  static TempDirCleaner* cleaner = [] {
    auto* listener = new TempDirCleaner;  // owned by gtest's listener list
    ::testing::UnitTest::GetInstance()->listeners().Append(listener);
    return listener;
  }();
  return *cleaner;
}

}  // namespace

std::filesystem::path shared_data_dir() {
  if (const char* shared = std::getenv("FSLAM_SHARED_DIR")) return std::filesystem::path(shared) / "data";
  const char* source = std::getenv("FSLAM_SOURCE_DIR");
  const std::filesystem::path root = source ? std::filesystem::path(source) : std::filesystem::current_path();
  return root.parent_path() / "shared" / "data";
}

std::filesystem::path make_temp_dir(const std::string& name) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string tag = name;
  if (info != nullptr) tag += std::string("_") + info->test_suite_name() + "_" + info->name();
  for (char& c : tag) {
    if (c == '/') c = '_';
  }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("fslam_test_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Inside a test it is that test's alone; made by a suite's set-up it serves several tests and stays.
  if (info != nullptr) temp_dir_cleaner().add(dir);
  return dir;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

}  // namespace fslam::testing
