// fslam: one program for training, online SLAM, evaluation and export (DESIGN.md §1).
#include <spdlog/spdlog.h>

#include <exception>
#include <iostream>
#include <optional>
#include <string>

#include "command.h"
#include "fslam/io/runtime.h"
#include "fslam/io/torch_runtime.h"

namespace {

// The first positional argument when it names no subcommand. CLI11 answers `fslam no-such-command --help` with the
// root help and exit status 0 (the help flag wins before the positional is checked), so a mistyped subcommand
// looked like a success; without --help it said only "A subcommand is required".
std::optional<std::string> unknown_subcommand(const CLI::App& app, int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--log-level") {
      ++i;  // its value
      continue;
    }
    if (arg.rfind('-', 0) == 0) continue;
    for (const CLI::App* command : app.get_subcommands({}))
      if (command->check_name(arg)) return std::nullopt;
    return arg;
  }
  return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fslam: learned monocular dense SLAM with foundation-model priors (FoundationSLAM)", "fslam"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")->capture_default_str();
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
  fslam::cli::add_view_command(app);
  fslam::cli::add_export_map_command(app);

  if (const std::optional<std::string> name = unknown_subcommand(app, argc, argv))
    return app.exit(CLI::ExtrasError("unknown subcommand '" + *name + "' (`fslam --help` lists them)",
                                     CLI::ExitCodes::ExtrasError));
  try {
    fslam::io::check_torch_runtime();  // a mismatched LibTorch is named before any command uses it
    fslam::io::configure_threads(0);   // fixed from the start, even for commands without runtime.threads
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
