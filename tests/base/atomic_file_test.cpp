#include "fslam/base/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <string>
#include <vector>

#include "base_test_support.h"
#include "fslam/util/check.h"

namespace fslam::base {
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

TEST(AtomicFile, StreamedWriteJoinsTheChunks) {
  const auto dir = testing::make_temp_dir("atomic");
  write_atomic_streamed(dir / "a.bin", [](const ChunkSink& sink) {
    sink("ab", 2);
    sink("", 0);
    sink("cde", 3);
  });
  EXPECT_EQ(testing::read_file(dir / "a.bin"), "abcde");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
}

TEST(AtomicFile, FailedStreamedWriterLeavesTheOldFileIntact) {
  const auto dir = testing::make_temp_dir("atomic");
  write_file_atomic(dir / "a.bin", "old");
  EXPECT_THROW(write_atomic_streamed(dir / "a.bin",
                                     [](const ChunkSink& sink) {
                                       sink("partial", 7);
                                       throw fslam::Error("writer died");
                                     }),
               fslam::Error);
  EXPECT_EQ(testing::read_file(dir / "a.bin"), "old");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
}

TEST(AtomicFile, ADirectoryThatCannotBeMadeIsNamed) {
  const auto dir = testing::make_temp_dir("atomic");
  write_file_atomic(dir / "file", "a regular file");
  try {
    write_file_atomic(dir / "file" / "sub" / "a.txt", "x");
    FAIL() << "no error for a path under a regular file";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find((dir / "file" / "sub").string()), std::string::npos) << error.what();
  }
}

// The temporary files of writers that are gone (a killed run's) are removed; a live writer's and other files stay.
TEST(AtomicFile, RemovesOnlyAbandonedTemporaries) {
  const auto dir = testing::make_temp_dir("atomic");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) ::_exit(0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);  // reaped: no process has this id now
  const std::string dead = std::to_string(child), alive = std::to_string(::getpid());
  const std::vector<std::string> names = {".step_1.pt.tmp." + dead,
                                          ".model.fslam.tmp." + dead,
                                          ".cloud.ply.tmp." + alive,
                                          "step_1.pt",
                                          "notes.tmp." + dead,
                                          ".trajectory.txt.tmp.x" + dead,
                                          ".tmp." + dead};
  for (const std::string& name : names) std::ofstream(dir / name) << "x";
  EXPECT_EQ(remove_abandoned_temporaries(dir, "model.fslam"), 1);
  EXPECT_FALSE(std::filesystem::exists(dir / (".model.fslam.tmp." + dead)));
  EXPECT_EQ(remove_abandoned_temporaries(dir), 1);
  EXPECT_FALSE(std::filesystem::exists(dir / (".step_1.pt.tmp." + dead)));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 5);
  EXPECT_EQ(remove_abandoned_temporaries(dir / "none"), 0);
}

}  // namespace
}  // namespace fslam::base
