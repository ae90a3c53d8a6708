// `fslam train --nproc N`: runs N data-parallel workers on this machine and supervises them. Each worker is this
// executable again (same arguments) with RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR and MASTER_PORT set; when one
// fails, the others are stopped so that none waits in a collective forever.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace fslam::train {

struct WorkerLaunchOptions {
  int64_t workers = 2;  // ≥ 1
  std::string master_addr = "127.0.0.1";
  int64_t master_port = 0;                                    // 0: a free port of this machine
  std::chrono::milliseconds grace{std::chrono::seconds(20)};  // SIGTERM → SIGKILL of the survivors
  std::string executable = "/proc/self/exe";                  // what the workers run (command[0] is only their argv[0])
};

// This process's command line (/proc/self/cmdline).
std::vector<std::string> own_command_line();

// Runs options.executable with arguments `command` (argv, command[0] included) as the workers and waits for all
// of them. SIGINT/SIGTERM received meanwhile are forwarded to the workers (they checkpoint and exit). Throws
// fslam::Error naming the first worker that failed (exit status or signal) after stopping the others, or saying
// the run was interrupted.
void run_local_workers(const std::vector<std::string>& command, const WorkerLaunchOptions& options);

}  // namespace fslam::train
