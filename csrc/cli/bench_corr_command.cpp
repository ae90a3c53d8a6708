// `fslam bench corr`: the correlation layer's benchmark (fslam/corr/corr_benchmark.h) from the command line.
#include <ATen/Parallel.h>

#include <fstream>
#include <iostream>
#include <memory>

#include "command.h"
#include "fslam/base/atomic_file.h"
#include "fslam/corr/corr_benchmark.h"
#include "fslam/io/runtime.h"
#include "fslam/util/check.h"

namespace fslam::cli {

void add_bench_corr_command(CLI::App& bench) {
  auto options = std::make_shared<corr::CorrBenchOptions>();
  auto output = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(0);
  CLI::App* command = bench.add_subcommand(
      "corr", "correlation: composite vs kernel vs memory-efficient, forward and forward+backward");
  command->add_option("--edges", options->edges, "edge counts to run")->capture_default_str()->delimiter(',');
  command->add_option("--height", options->height, "grid height (1/8 resolution)")->capture_default_str();
  command->add_option("--width", options->width, "grid width (1/8 resolution)")->capture_default_str();
  command->add_option("--channels", options->channels, "feature channels")->capture_default_str();
  command->add_option("--repeats", options->repeats, "timed repetitions (median reported)")->capture_default_str();
  command->add_option("--device", options->device, "cpu or cuda")->capture_default_str();
  command->add_option("--dtype", options->dtype, "float32, float16 or bfloat16 (reduced types: cuda)")
      ->capture_default_str();
  command->add_flag("!--no-composite", options->composite, "skip the composite reference");
  command->add_option("--scope", options->scope, "lookup (pyramid given), full (from the maps) or all")
      ->capture_default_str();
  command->add_option("--seed", options->seed, "seed of the random inputs")->capture_default_str();
  command->add_option("--threads", *threads, "intra-op threads (0: all cores)")->capture_default_str();
  command->add_option("--output", *output, "also write the Markdown table to this file");
  command->callback([options, output, threads] {
    FSLAM_CHECK(*threads >= 0, "bench corr: --threads must be >= 0, got ", *threads);
    io::configure_threads(*threads);
    const corr::CorrBenchResult result = corr::run_corr_benchmark(*options);
    const std::string table = corr::corr_benchmark_markdown(result, *options);
    std::cout << table;
    if (!output->empty()) base::write_file_atomic(*output, table);
  });
}

}  // namespace fslam::cli
