// `fslam bench slam`: the SLAM driver's benchmark (fslam/slam/slam_benchmark.h) from the command line.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "command.h"
#include "fslam/base/atomic_file.h"
#include "fslam/io/runtime.h"
#include "fslam/slam/classical_flow_source.h"
#include "fslam/slam/slam_benchmark.h"
#include "fslam/util/check.h"

namespace fslam::cli {
namespace {

// Where the classical source's time went in the timed run, and that no pair was computed twice.
std::string classical_stages_markdown(const slam::ClassicalFlowStats& stats, const slam::SlamBenchResult& r) {
  std::ostringstream out;
  char line[512];
  const double total = r.total_seconds();
  out << "\nClassical flow source (ClassicalFlowSource::stats(), the same run; pairs: DIS both ways, checks, "
         "pooling; one computation serves both directions):\n\n| part | count | s | ms per frame | share |\n"
         "|---|---:|---:|---:|---:|\n";
  std::snprintf(line, sizeof(line), "| pairs computed | %lld | %.3f | %.1f | %.1f %% |\n",
                static_cast<long long>(stats.pairs_computed), stats.pair_seconds,
                1000.0 * stats.pair_seconds / r.frames, 100.0 * stats.pair_seconds / total);
  out << line;
  std::snprintf(line, sizeof(line), "| BA of the updates | - | %.3f | %.1f | %.1f %% |\n", stats.ba_seconds,
                1000.0 * stats.ba_seconds / r.frames, 100.0 * stats.ba_seconds / total);
  out << line;
  const double rest = std::max(0.0, total - stats.pair_seconds - stats.ba_seconds);
  std::snprintf(line, sizeof(line), "| the rest of the driver | - | %.3f | %.1f | %.1f %% |\n", rest,
                1000.0 * rest / r.frames, 100.0 * rest / total);
  out << line;
  std::snprintf(line, sizeof(line), "\nPair cache hits %lld, edge updates that reused their stored target %lld.\n",
                static_cast<long long>(stats.cache_hits), static_cast<long long>(stats.edge_reuses));
  out << line;
  return out.str();
}

}  // namespace

void add_bench_slam_command(CLI::App& bench) {
  auto options = std::make_shared<slam::SlamBenchOptions>();
  auto prior = std::make_shared<std::string>("foundationstereo");
  auto output = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(0);
  auto flow_source = std::make_shared<std::string>("network");
  auto preset = std::make_shared<std::string>("medium");
  CLI::App* command = bench.add_subcommand(
      "slam",
      "the whole SLAM driver (network flow source with random weights, or classical) on a generated "
      "sequence: FPS, stages");
  command->add_option("--flow-source", *flow_source, "network (random weights) or classical (OpenCV DIS, CPU)")
      ->capture_default_str();
  CLI::Option* preset_option =
      command->add_option("--dis-preset", *preset, "classical: DIS preset ultrafast, fast or medium")
          ->capture_default_str();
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
  command->callback([options, prior, output, threads, flow_source, preset, preset_option] {
    FSLAM_CHECK(*threads >= 0, "bench slam: --threads must be >= 0, got ", *threads);
    FSLAM_CHECK(*prior == "foundationstereo" || *prior == "none",
                "bench slam: --prior must be foundationstereo or none, got '", *prior, "'");
    FSLAM_CHECK(*flow_source == "network" || *flow_source == "classical",
                "bench slam: --flow-source must be network or classical, got '", *flow_source, "'");
    FSLAM_CHECK(*flow_source == "classical" || preset_option->count() == 0,
                "bench slam: --dis-preset is an option of --flow-source classical");
    options->prior = *prior == "foundationstereo";
    slam::BenchFlowSourceFactory make_source;
    if (*flow_source == "classical") {
      FSLAM_CHECK(options->device == "cpu", "bench slam: the classical flow source runs on the CPU, got --device ",
                  options->device);
      slam::ClassicalFlowOptions classical;
      FSLAM_CHECK(*preset == "ultrafast" || *preset == "fast" || *preset == "medium",
                  "bench slam: --dis-preset must be ultrafast, fast or medium, got '", *preset, "'");
      classical.preset = *preset == "ultrafast" ? slam::DisPreset::kUltrafast
                         : *preset == "fast"    ? slam::DisPreset::kFast
                                                : slam::DisPreset::kMedium;
      options->prior = false;
      make_source = [classical] { return std::make_shared<slam::ClassicalFlowSource>(classical); };
    }
    io::configure_threads(*threads);
    const slam::SlamBenchResult result = slam::run_slam_benchmark(*options, make_source);
    std::string table = slam::slam_benchmark_markdown(result, *options);
    if (const auto classical = std::dynamic_pointer_cast<slam::ClassicalFlowSource>(result.source)) {
      table += classical_stages_markdown(classical->stats(), result);
    }
    std::cout << table;
    if (!output->empty()) base::write_file_atomic(*output, table);
  });
}

}  // namespace fslam::cli
