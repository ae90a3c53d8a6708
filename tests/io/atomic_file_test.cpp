#include "fslam/io/atomic_file.h"

#include <gtest/gtest.h>

#include <fstream>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::io {
namespace {

TEST(AtomicFile, WritesAndReplaces) {
  const auto dir = testing::make_temp_dir("atomic");
  write_file_atomic(dir / "sub" / "a.txt", "first");
  write_file_atomic(dir / "sub" / "a.txt", "second");
  EXPECT_EQ(testing::read_file(dir / "sub" / "a.txt"), "second");
  // No temporary files are left behind.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir / "sub"), {}), 1);
}

TEST(AtomicFile, FailedWriterLeavesTheOldFileIntact) {
  const auto dir = testing::make_temp_dir("atomic");
  write_file_atomic(dir / "a.txt", "old");
  EXPECT_THROW(write_atomic_with(dir / "a.txt",
                                 [](const std::filesystem::path& tmp) {
                                   std::ofstream(tmp) << "partial";
                                   throw fslam::Error("writer died");
                                 }),
               fslam::Error);
  EXPECT_EQ(testing::read_file(dir / "a.txt"), "old");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
}

TEST(AtomicFile, UnwritableDirectoryIsAnError) {
  EXPECT_THROW(write_file_atomic("/proc/fslam_cannot_write_here/a.txt", "x"), std::exception);
}

}  // namespace
}  // namespace fslam::io
