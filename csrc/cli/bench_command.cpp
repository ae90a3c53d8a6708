// `fslam bench <kernel>`: benchmarks of the kernels, time and peak memory as Markdown tables. One file per
// benchmark (bench_<name>_command.cpp) defines add_bench_<name>_command; register it below.
#include "command.h"

namespace fslam::cli {

void add_bench_corr_command(CLI::App& bench);   // bench_corr_command.cpp
void add_bench_ba_command(CLI::App& bench);     // bench_ba_command.cpp
void add_bench_net_command(CLI::App& bench);    // bench_net_command.cpp
void add_bench_train_command(CLI::App& bench);  // bench_train_command.cpp
void add_bench_slam_command(CLI::App& bench);   // bench_slam_command.cpp

void add_bench_command(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "benchmarks of the kernels (time and peak memory, Markdown)");
  bench->require_subcommand(1);
  add_bench_corr_command(*bench);
  add_bench_ba_command(*bench);
  add_bench_net_command(*bench);
  add_bench_train_command(*bench);
  add_bench_slam_command(*bench);
}

}  // namespace fslam::cli
