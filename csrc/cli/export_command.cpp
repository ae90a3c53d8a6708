// `fslam export --weights CKPT --output model.fslam [--half]`: the deployment file (fslam/io/model_file.h,
// docs/deployment.md) from a training checkpoint (or an exported file, e.g. to re-export it in fp16).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "command.h"
#include "fslam/base/atomic_file.h"
#include "fslam/io/model_file.h"
#include "fslam/version.h"

namespace fslam::cli {
namespace {

struct ExportCommandOptions {
  std::string weights, output;
  bool half = false;
};

std::string megabytes(int64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f MB", static_cast<double>(bytes) / 1e6);
  return text;
}

}  // namespace

void add_export_command(CLI::App& app) {
  CLI::App* command =
      app.add_subcommand("export", "write a deployment model file (inference weights + model config + metadata)");
  auto o = std::make_shared<ExportCommandOptions>();
  command->add_option("--weights", o->weights, "training checkpoint (or an exported .fslam file)")->required();
  command->add_option("--output", o->output, "the model file to write, e.g. model.fslam")->required();
  command->add_flag("--half", o->half, "store the weights as float16 (half the size; loaded back as float32)");
  command->callback([o] {
    const auto start = std::chrono::steady_clock::now();
    // An export killed while writing left its temporary file beside the output (nothing else would remove it).
    const std::filesystem::path output(o->output);
    const std::filesystem::path dir = output.has_parent_path() ? output.parent_path() : ".";
    if (const int64_t removed = base::remove_abandoned_temporaries(dir, output.filename().string()); removed > 0)
      spdlog::info("export: removed {} temporary file(s) of a killed export of {}", removed, o->output);
    const io::ExportSummary summary = io::export_model(o->weights, o->output, o->half, kVersion);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char elapsed[32];
    std::snprintf(elapsed, sizeof(elapsed), "%.2f s", seconds);
    std::cout << "wrote " << o->output << ": " << megabytes(summary.bytes) << " (" << summary.bytes << " bytes), "
              << summary.parameter_count << " parameters stored as " << summary.storage_dtype << ", prior "
              << net::prior_kind_name(summary.prior) << ", training step " << summary.step << ", from " << o->weights
              << " in " << elapsed << "\n";
  });
}

}  // namespace fslam::cli
