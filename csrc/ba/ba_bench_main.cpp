// fslam_ba_bench: the BA benchmark without the CLI (core-only builds, e.g. on a GPU machine).
//   fslam_ba_bench [--device cpu|cuda] [--keyframes 8,16,32,64,128] [--implementations torch,fused]
//                  [--height H] [--width W] [--repeats N] [--no-geometry] [--weighted-fraction F] [--threads N]
// Prints the Markdown table of ba_benchmark.h on stdout.
#include <ATen/Parallel.h>

#include <exception>
#include <iostream>
#include <sstream>
#include <string>

#include "fslam/ba/ba_benchmark.h"
#include "fslam/util/check.h"

int main(int argc, char** argv) {
  try {
    fslam::ba::BaBenchOptions options;
    for (int k = 1; k < argc; ++k) {
      const std::string arg = argv[k];
      auto value = [&]() -> std::string {
        FSLAM_CHECK(k + 1 < argc, "fslam_ba_bench: ", arg, " needs a value");
        return argv[++k];
      };
      auto list = [&]() {
        std::vector<std::string> items;
        std::stringstream stream(value());
        for (std::string item; std::getline(stream, item, ',');) items.push_back(item);
        return items;
      };
      if (arg == "--device") {
        options.device = value();
      } else if (arg == "--keyframes") {
        options.keyframes.clear();
        for (const std::string& item : list()) options.keyframes.push_back(std::stoll(item));
      } else if (arg == "--implementations") {
        options.implementations = list();
      } else if (arg == "--height") {
        options.height = std::stoll(value());
      } else if (arg == "--width") {
        options.width = std::stoll(value());
      } else if (arg == "--repeats") {
        options.repeats = std::stoll(value());
      } else if (arg == "--no-geometry") {
        options.geometry = false;
      } else if (arg == "--weighted-fraction") {
        options.weighted_fraction = std::stod(value());
      } else if (arg == "--threads") {
        at::set_num_threads(std::stoi(value()));
      } else {
        throw fslam::Error("fslam_ba_bench: unknown argument '" + arg + "'");
      }
    }
    std::cout << fslam::ba::ba_benchmark_markdown(fslam::ba::run_ba_benchmark(options), options);
  } catch (const std::exception& error) {
    std::cerr << "error: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
