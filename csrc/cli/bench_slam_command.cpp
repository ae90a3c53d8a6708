// `fslam bench slam`: the SLAM driver's benchmark (fslam/slam/slam_benchmark.h) from the command line.
#include <iostream>
#include <memory>

#include "command.h"
#include "fslam/io/atomic_file.h"
#include "fslam/io/runtime.h"
#include "fslam/slam/slam_benchmark.h"
#include "fslam/util/check.h"

namespace fslam::cli {

void add_bench_slam_command(CLI::App& bench) {
  auto options = std::make_shared<slam::SlamBenchOptions>();
  auto prior = std::make_shared<std::string>("foundationstereo");
  auto output = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(0);
  CLI::App* command = bench.add_subcommand(
      "slam", "the whole SLAM driver (network flow source, random weights) on a generated sequence: FPS, stages");
  command->add_option("--device", options->device, "cpu, cuda or cuda:N")->capture_default_str();
  command->add_option("--height", options->height, "working height (multiple of 64 with the prior, else of 8)")
      ->capture_default_str();
  command->add_option("--width", options->width, "working width (multiple of 64 with the prior, else of 8)")
      ->capture_default_str();
  command->add_option("--frames", options->frames, "frames of the timed run")->capture_default_str();
  command->add_option("--warmup-frames", options->warmup_frames, "frames of the untimed warm-up run (0: none)")
      ->capture_default_str();
  command->add_option("--keyframe-interval", options->keyframe_interval, "every K-th frame becomes a keyframe")
      ->capture_default_str();
  command->add_option("--prior", *prior, "foundationstereo (random weights) or none")->capture_default_str();
  command->add_option("--prior-dtype", options->prior_dtype, "the prior's dtype: fp32, bf16, fp16 (reduced: cuda)")
      ->capture_default_str();
  command
      ->add_option("--network-dtype", options->network_dtype,
                   "autocast dtype of the trainable convolutions: fp32, bf16, fp16 (reduced: cuda)")
      ->capture_default_str();
  command->add_flag("!--no-half-features", options->half_features, "keep keyframe features in fp32 on CUDA");
  command->add_option("--seed", options->seed, "seed of the sequence and the weights")->capture_default_str();
  command->add_option("--threads", *threads, "intra-op threads (0: all cores)")->capture_default_str();
  command->add_option("--output", *output, "also write the Markdown tables to this file");
  command->callback([options, prior, output, threads] {
    FSLAM_CHECK(*threads >= 0, "bench slam: --threads must be >= 0, got ", *threads);
    FSLAM_CHECK(*prior == "foundationstereo" || *prior == "none",
                "bench slam: --prior must be foundationstereo or none, got '", *prior, "'");
    options->prior = *prior == "foundationstereo";
    io::configure_threads(*threads);
    const std::string table = slam::slam_benchmark_markdown(slam::run_slam_benchmark(*options), *options);
    std::cout << table;
    if (!output->empty()) io::write_file_atomic(*output, table);
  });
}

}  // namespace fslam::cli
