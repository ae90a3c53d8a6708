// `fslam bench net`: the network benchmark (fslam/net/net_benchmark.h) from the command line.
#include <ATen/Parallel.h>

#include <iostream>
#include <memory>

#include "command.h"
#include "fslam/base/atomic_file.h"
#include "fslam/io/runtime.h"
#include "fslam/net/net_benchmark.h"
#include "fslam/util/check.h"

namespace fslam::cli {

void add_bench_net_command(CLI::App& bench) {
  auto options = std::make_shared<net::NetBenchOptions>();
  auto output = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(0);
  CLI::App* command = bench.add_subcommand(
      "net", "network: FeatureNet, ContextNet, adaptation branch, one update step, a training iteration");
  command->add_option("--height", options->height, "working-resolution height (multiple of 64)")->capture_default_str();
  command->add_option("--width", options->width, "working-resolution width (multiple of 64)")->capture_default_str();
  command->add_option("--frames", options->frames, "frames of the band graph |i - j| <= 2")->capture_default_str();
  command->add_option("--repeats", options->repeats, "timed calls after one warm-up (median reported)")
      ->capture_default_str();
  command->add_option("--device", options->device, "cpu or cuda")->capture_default_str();
  command->add_option("--dtypes", options->dtypes, "prior dtypes: float32, float16, bfloat16 (reduced: cuda)")
      ->capture_default_str()
      ->delimiter(',');
  command->add_option("--parts", options->parts, "FeatureNet, ContextNet, adaptation, step, encode+step")
      ->capture_default_str()
      ->delimiter(',');
  command->add_option("--seed", options->seed, "seed of the inputs and weights")->capture_default_str();
  command->add_option("--threads", *threads, "intra-op threads (0: all cores)")->capture_default_str();
  command->add_option("--output", *output, "also write the Markdown table to this file");
  command->callback([options, output, threads] {
    FSLAM_CHECK(*threads >= 0, "bench net: --threads must be >= 0, got ", *threads);
    io::configure_threads(*threads);
    const std::string table = net::net_benchmark_markdown(net::run_net_benchmark(*options), *options);
    std::cout << table;
    if (!output->empty()) base::write_file_atomic(*output, table);
  });
}

}  // namespace fslam::cli
