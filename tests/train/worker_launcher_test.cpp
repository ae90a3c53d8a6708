// The --nproc supervisor: workers get their rank environment, and one failing worker stops the others.
#include "fslam/train/worker_launcher.h"

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::train {
namespace {

WorkerLaunchOptions shell_workers(int64_t workers) {
  WorkerLaunchOptions options;
  options.workers = workers;
  options.executable = "/bin/sh";
  options.grace = std::chrono::seconds(2);
  return options;
}

TEST(WorkerLauncher, EveryWorkerGetsItsRankEnvironment) {
  const auto dir = testing::make_temp_dir("worker_launcher");
  const std::string script =
      "echo \"$RANK $LOCAL_RANK $WORLD_SIZE $MASTER_ADDR $MASTER_PORT\" > " + dir.string() + "/rank_$RANK.txt";
  run_local_workers({"sh", "-c", script}, shell_workers(3));
  std::string port;
  for (int rank = 0; rank < 3; ++rank) {
    std::stringstream fields(testing::read_file(dir / ("rank_" + std::to_string(rank) + ".txt")));
    std::string r, local, world, addr, p;
    fields >> r >> local >> world >> addr >> p;
    EXPECT_EQ(r, std::to_string(rank));
    EXPECT_EQ(local, std::to_string(rank));
    EXPECT_EQ(world, "3");
    EXPECT_EQ(addr, "127.0.0.1");
    EXPECT_GT(std::stoi(p), 0);
    if (rank > 0) {
      EXPECT_EQ(p, port) << "all workers must meet at one port";
    }
    port = p;
  }
}

TEST(WorkerLauncher, AFailingWorkerStopsTheOthersWithAMessage) {
  // Rank 1 fails at once; rank 0 would run for a minute unless stopped.
  const auto start = std::chrono::steady_clock::now();
  std::string message;
  try {
    run_local_workers({"sh", "-c", "if [ \"$RANK\" = 1 ]; then exit 3; fi; exec sleep 60"}, shell_workers(2));
  } catch (const fslam::Error& error) {
    message = error.what();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(message.find("worker rank 1 of 2 exited with status 3"), std::string::npos) << message;
  EXPECT_LT(seconds, 30.0) << "rank 0 was not stopped";
}

}  // namespace
}  // namespace fslam::train
