// `fslam version`: what was built and what this machine offers.
#include <ATen/Parallel.h>
#include <torch/cuda.h>
#include <torch/version.h>

#include <iostream>

#include "command.h"
#include "fslam/io/torch_runtime.h"
#include "fslam/version.h"

namespace fslam::cli {

void add_version_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand("version", "print versions, CUDA support and thread count");
  command->callback([] {
    std::cout << "fslam " << kVersion << "\n";
    std::cout << "LibTorch " << TORCH_VERSION << " (compiled against)\n";
    const auto library = io::loaded_torch_library();
    const auto runtime = library ? io::torch_package_version(*library) : std::nullopt;
    std::cout << "LibTorch at run time: " << runtime.value_or("unknown") << " ("
              << (library ? library->string() : std::string("library not found")) << ")\n";
    std::cout << "numpy " << kConfiguredNumpyVersion << ", evo " << kConfiguredEvoVersion
              << " (the Python environment when the build was configured)\n";
    std::cout << "CUDA kernels compiled in: " << (kCudaKernelsCompiled ? "yes" : "no") << "\n";
    const bool device = torch::cuda::is_available();
    std::cout << "CUDA device present: " << (device ? "yes" : "no");
    if (device) std::cout << " (" << torch::cuda::device_count() << " devices)";
    std::cout << "\n";
    std::cout << "intra-op threads: " << at::get_num_threads() << "\n";
  });
}

}  // namespace fslam::cli
