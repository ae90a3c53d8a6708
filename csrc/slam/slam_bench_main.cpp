// fslam_slam_bench: the SLAM driver's benchmark without the CLI (core-only builds, e.g. on a GPU machine).
//   fslam_slam_bench [--device cpu|cuda|cuda:N] [--height 384] [--width 512] [--frames 120] [--warmup-frames 16]
//                    [--keyframe-interval 4] [--prior foundationstereo|none] [--prior-dtype fp32|bf16|fp16]
//                    [--network-dtype fp32|bf16|fp16] [--no-half-features] [--seed N] [--threads N]
// Prints the Markdown tables of slam_benchmark.h on stdout; progress on stderr.
#include <ATen/Parallel.h>

#include <exception>
#include <iostream>
#include <string>

#include "fslam/slam/slam_benchmark.h"
#include "fslam/util/check.h"

namespace {

int64_t integer(const std::string& option, const std::string& text) {
  size_t used = 0;
  int64_t value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  FSLAM_CHECK(used > 0 && used == text.size(), "fslam_slam_bench: ", option, " needs an integer, got '", text, "'");
  return value;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    fslam::slam::SlamBenchOptions options;
    for (int k = 1; k < argc; ++k) {
      const std::string arg = argv[k];
      auto value = [&]() -> std::string {
        FSLAM_CHECK(k + 1 < argc, "fslam_slam_bench: ", arg, " needs a value");
        return argv[++k];
      };
      if (arg == "--device") {
        options.device = value();
      } else if (arg == "--height") {
        options.height = integer(arg, value());
      } else if (arg == "--width") {
        options.width = integer(arg, value());
      } else if (arg == "--frames") {
        options.frames = integer(arg, value());
      } else if (arg == "--warmup-frames") {
        options.warmup_frames = integer(arg, value());
      } else if (arg == "--keyframe-interval") {
        options.keyframe_interval = integer(arg, value());
      } else if (arg == "--prior") {
        const std::string prior = value();
        FSLAM_CHECK(prior == "foundationstereo" || prior == "none",
                    "fslam_slam_bench: --prior must be foundationstereo or none, got '", prior, "'");
        options.prior = prior == "foundationstereo";
      } else if (arg == "--prior-dtype") {
        options.prior_dtype = value();
      } else if (arg == "--network-dtype") {
        options.network_dtype = value();
      } else if (arg == "--no-half-features") {
        options.half_features = false;
      } else if (arg == "--seed") {
        options.seed = static_cast<uint64_t>(integer(arg, value()));
      } else if (arg == "--threads") {
        const int64_t threads = integer(arg, value());
        FSLAM_CHECK(threads >= 1, "fslam_slam_bench: --threads must be >= 1, got ", threads);
        at::set_num_threads(static_cast<int>(threads));
      } else {
        throw fslam::Error("fslam_slam_bench: unknown argument '" + arg + "'");
      }
    }
    const auto result = fslam::slam::run_slam_benchmark(options);
    std::cout << fslam::slam::slam_benchmark_markdown(result, options);
  } catch (const std::exception& error) {
    std::cerr << "error: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
