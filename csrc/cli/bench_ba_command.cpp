// `fslam bench ba`: the BA layer's benchmark (fslam/ba/ba_benchmark.h) from the command line.
#include <ATen/Parallel.h>

#include <iostream>
#include <memory>

#include "command.h"
#include "fslam/ba/ba_benchmark.h"
#include "fslam/base/atomic_file.h"
#include "fslam/io/cpu_block_cache.h"
#include "fslam/io/runtime.h"
#include "fslam/util/check.h"

namespace fslam::cli {

void add_bench_ba_command(CLI::App& bench) {
  auto options = std::make_shared<ba::BaBenchOptions>();
  auto output = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(0);
  auto cpu_cache_mb = std::make_shared<int64_t>(512);
  CLI::App* command = bench.add_subcommand(
      "ba", "bundle adjustment: time per step of the torch-op and fused implementations on SLAM-like graphs");
  command->add_option("--keyframes", options->keyframes, "keyframe counts to run")
      ->capture_default_str()
      ->delimiter(',');
  command->add_option("--height", options->height, "grid height (1/8 resolution)")->capture_default_str();
  command->add_option("--width", options->width, "grid width (1/8 resolution)")->capture_default_str();
  command->add_option("--repeats", options->repeats, "timed steps per configuration (median reported)")
      ->capture_default_str();
  command->add_option("--implementations", options->implementations, "torch and/or fused")
      ->capture_default_str()
      ->delimiter(',');
  command->add_option("--device", options->device, "cpu or cuda")->capture_default_str();
  command->add_flag("!--no-geometry", options->geometry, "flow residual only (DROID-SLAM's BA)");
  command
      ->add_option("--weighted-fraction", options->weighted_fraction,
                   "fraction of the pixels whose flow carries weight (a classical flow: ~0.2)")
      ->capture_default_str();
  command->add_option("--seed", options->seed, "seed of the synthetic problem")->capture_default_str();
  command->add_option("--threads", *threads, "intra-op threads (0: all cores)")->capture_default_str();
  command
      ->add_option("--cpu-cache-mb", *cpu_cache_mb,
                   "freed CPU memory kept for reuse, MiB (as runtime.cpu_cache_mb; 0 = off)")
      ->capture_default_str();
  command->add_option("--output", *output, "also write the Markdown table to this file");
  command->callback([options, output, threads, cpu_cache_mb] {
    FSLAM_CHECK(*threads >= 0, "bench ba: --threads must be >= 0, got ", *threads);
    io::configure_threads(*threads);
    io::configure_cpu_block_cache(*cpu_cache_mb * (int64_t{1} << 20));
    const std::string table = ba::ba_benchmark_markdown(ba::run_ba_benchmark(*options), *options);
    std::cout << table;
    if (!output->empty()) base::write_file_atomic(*output, table);
  });
}

}  // namespace fslam::cli
