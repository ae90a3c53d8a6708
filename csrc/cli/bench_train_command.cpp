// `fslam bench train`: the training-step benchmark (fslam/train/train_benchmark.h) from the command line.
#include <iostream>
#include <memory>

#include "command.h"
#include "fslam/base/atomic_file.h"
#include "fslam/io/runtime.h"
#include "fslam/train/train_benchmark.h"
#include "fslam/util/check.h"

namespace fslam::cli {

void add_bench_train_command(CLI::App& bench) {
  auto options = std::make_shared<train::TrainBenchOptions>();
  auto output = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(0);
  CLI::App* command =
      bench.add_subcommand("train", "one training step (Trainer::train_step) split into stages: time and peak memory");
  command->add_option("--height", options->height, "clip height (multiple of 8)")->capture_default_str();
  command->add_option("--width", options->width, "clip width (multiple of 8)")->capture_default_str();
  command->add_option("--frames", options->frames, "frames per clip")->capture_default_str();
  command->add_option("--radius", options->radius, "edges |i - j| <= radius, both directions")->capture_default_str();
  command->add_option("--iterations", options->iterations, "update iterations per step")->capture_default_str();
  command->add_option("--prior", options->prior, "none or foundationstereo (random weights)")->capture_default_str();
  command->add_option("--device", options->device, "cpu or cuda")->capture_default_str();
  command->add_option("--amp", options->precisions, "train.amp values: none, bf16, fp16 (reduced: cuda)")
      ->capture_default_str()
      ->delimiter(',');
  command->add_option("--repeats", options->repeats, "timed steps after one warm-up (median reported)")
      ->capture_default_str();
  command->add_option("--seed", options->seed, "seed of the clip and the weights")->capture_default_str();
  command->add_option("--threads", *threads, "intra-op threads (0: all cores)")->capture_default_str();
  command->add_option("--output", *output, "also write the Markdown tables to this file");
  command->callback([options, output, threads] {
    FSLAM_CHECK(*threads >= 0, "bench train: --threads must be >= 0, got ", *threads);
    io::configure_threads(*threads);
    const std::string table = train::train_benchmark_markdown(train::run_train_benchmark(*options), *options);
    std::cout << table;
    if (!output->empty()) base::write_file_atomic(*output, table);
  });
}

}  // namespace fslam::cli
