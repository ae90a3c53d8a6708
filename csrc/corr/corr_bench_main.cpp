// fslam_corr_bench: the correlation benchmark without the CLI (core-only builds, e.g. on a GPU machine).
//   fslam_corr_bench [--device cpu|cuda] [--dtype float32|float16|bfloat16] [--edges 18,48] [--repeats N]
//                    [--no-composite] [--scope all|lookup|full]
//                    [--threads N] [--info]
// Prints the Markdown table of corr_benchmark.h on stdout; progress on stderr.
#include <ATen/Parallel.h>

#include <cstdlib>
#include <exception>
#include <iostream>
#include <sstream>
#include <string>

#include "fslam/corr/corr_benchmark.h"
#include "fslam/util/check.h"

int main(int argc, char** argv) {
  try {
    fslam::corr::CorrBenchOptions options;
    for (int k = 1; k < argc; ++k) {
      const std::string arg = argv[k];
      auto value = [&]() -> std::string {
        FSLAM_CHECK(k + 1 < argc, "fslam_corr_bench: ", arg, " needs a value");
        return argv[++k];
      };
      if (arg == "--device") {
        options.device = value();
      } else if (arg == "--dtype") {
        options.dtype = value();
      } else if (arg == "--edges") {
        options.edges.clear();
        std::stringstream list(value());
        for (std::string item; std::getline(list, item, ',');) options.edges.push_back(std::stoll(item));
      } else if (arg == "--repeats") {
        options.repeats = std::stoll(value());
      } else if (arg == "--scope") {
        options.scope = value();
      } else if (arg == "--no-composite") {
        options.composite = false;
      } else if (arg == "--info") {
        std::cerr << at::get_parallel_info();
      } else if (arg == "--threads") {
        at::set_num_threads(std::stoi(value()));
      } else {
        throw fslam::Error("fslam_corr_bench: unknown argument '" + arg + "'");
      }
    }
    const auto result = fslam::corr::run_corr_benchmark(options);
    std::cout << fslam::corr::corr_benchmark_markdown(result, options);
  } catch (const std::exception& error) {
    std::cerr << "error: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
