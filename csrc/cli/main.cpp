// fslam: one program for training, online SLAM, evaluation and export (DESIGN.md §1).
#include <spdlog/spdlog.h>

#include <exception>
#include <iostream>

#include "command.h"
#include "fslam/io/runtime.h"

int main(int argc, char** argv) {
  CLI::App app{"fslam: learned monocular dense SLAM with foundation-model priors (FoundationSLAM)", "fslam"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->capture_default_str();
  app.parse_complete_callback([&] { fslam::io::set_log_level(log_level); });

  fslam::cli::add_version_command(app);
  fslam::cli::add_config_command(app);
  fslam::cli::add_synth_command(app);
  fslam::cli::add_bench_command(app);
  fslam::cli::add_evaluate_traj_command(app);
  fslam::cli::add_evaluate_command(app);
  fslam::cli::add_evaluate_map_command(app);
  fslam::cli::add_train_command(app);
  fslam::cli::add_slam_command(app);
  fslam::cli::add_plot_training_command(app);
  fslam::cli::add_prior_features_command(app);
  fslam::cli::add_export_command(app);

  try {
    fslam::io::configure_threads(0);  // fixed from the start, even for commands without runtime.threads
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  } catch (const std::exception& error) {
    spdlog::error("{}", error.what());
    std::cerr.flush();
    return 1;
  }
  return 0;
}
