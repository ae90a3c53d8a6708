// `fslam export-map RESULTS_DIR --format colmap|nerfstudio|ply --output DIR`: a SLAM run's keyframes and cloud for
// Gaussian-splatting and NeRF pipelines (fslam/eval/map_export.h).
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

#include "command.h"
#include "fslam/eval/map_export.h"

namespace fslam::cli {
namespace {

struct ExportMapCommandOptions {
  std::string results, format, output;
};

void run_export_map_command(const ExportMapCommandOptions& o) {
  const eval::MapFormat format = eval::parse_map_format(o.format);
  const eval::MapExportSummary summary = eval::export_map(eval::read_slam_results(o.results), format, o.output);
  spdlog::info("export-map: {} into {}: {} images, {} points, {} files", o.format, o.output, summary.images,
               summary.points, summary.written.size());
}

}  // namespace

void add_export_map_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand(
      "export-map", "a SLAM run's keyframes and cloud as a COLMAP text model, nerfstudio transforms.json or PLY");
  auto o = std::make_shared<ExportMapCommandOptions>();
  command->add_option("RESULTS_DIR", o->results, "what `fslam slam --output DIR` wrote")->required();
  command
      ->add_option("--format", o->format,
                   "colmap (sparse/0/*.txt + images/), nerfstudio (transforms.json + "
                   "images/ + depths/) or ply (cloud.ply)")
      ->required();
  command->add_option("--output", o->output, "output directory (created when missing)")->required();
  command->callback([o] { run_export_map_command(*o); });
}

}  // namespace fslam::cli
