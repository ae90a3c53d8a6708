// `fslam view RESULTS_DIR [--output FILE] [--max-points N] [--ground-truth PATH]`: one self-contained HTML page of a
// SLAM run (fslam/eval/viewer_page.h): cloud, trajectory, keyframe frusta and images, a frame slider.
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

#include "command.h"
#include "fslam/base/run_folder.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/eval/viewer_page.h"

namespace fslam::cli {
namespace {

namespace fs = std::filesystem;

struct ViewCommandOptions {
  std::string results, output, ground_truth, title;
  std::size_t max_points = eval::ViewerOptions{}.max_points;
};

void run_view_command(const ViewCommandOptions& o) {
  const eval::SlamResults results = eval::read_slam_results(o.results);
  eval::ViewerOptions options;
  options.max_points = o.max_points;
  options.title = o.title;
  if (!o.ground_truth.empty())
    options.ground_truth =
        eval::ground_truth_in_estimate_frame(base::read_trajectory(o.ground_truth), results.trajectory);
  const fs::path output = o.output.empty() ? base::RunFolder(o.results).viewer_page() : fs::path(o.output);
  const eval::ViewerPageInfo info = eval::write_viewer_page(output, results, options);
  spdlog::info("view: wrote {} ({:.1f} MB): {} of {} points, {} frames, {} keyframes{}", output.string(),
               info.bytes / 1e6, info.points_shown, info.points_total, results.trajectory.size(),
               results.keyframes.size(), options.ground_truth ? ", ground truth Sim(3)-aligned" : "");
}

}  // namespace

void add_view_command(CLI::App& app) {
  CLI::App* command =
      app.add_subcommand("view", "write one self-contained HTML page (WebGL) showing a SLAM run's map and trajectory");
  auto o = std::make_shared<ViewCommandOptions>();
  command->add_option("RESULTS_DIR", o->results, "what `fslam slam --output DIR` wrote")->required();
  command->add_option("--output", o->output, "the HTML file (default: RESULTS_DIR/viewer.html)");
  command->add_option("--max-points", o->max_points, "cloud points embedded at most (a uniform subsample beyond)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_option("--ground-truth", o->ground_truth,
                      "reference trajectory (TUM, EuRoC csv, KITTI, TartanAir pose_left.txt), drawn after the "
                      "evaluation's Sim(3) alignment");
  command->add_option("--title", o->title, "page title (default: the directory's name)");
  command->callback([o] { run_view_command(*o); });
}

}  // namespace fslam::cli
