// The contract between `fslam` main and its subcommands (one file each in csrc/cli/).
//
// Each subcommand file defines one `add_<name>_command(CLI::App&)` that creates the CLI11 subcommand, its options,
// and a callback that parses → validates → calls the library → writes. Callbacks report bad input by throwing
// fslam::Error (or std::exception); main prints "error: <what>" and exits with status 1.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "fslam/io/config.h"
#include "fslam/util/option_table.h"

namespace fslam::cli {

void add_version_command(CLI::App& app);
void add_config_command(CLI::App& app);
void add_synth_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_evaluate_traj_command(CLI::App& app);
void add_evaluate_command(CLI::App& app);
void add_evaluate_map_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_slam_command(CLI::App& app);
void add_plot_training_command(CLI::App& app);
void add_prior_features_command(CLI::App& app);
void add_export_command(CLI::App& app);
void add_view_command(CLI::App& app);
void add_export_map_command(CLI::App& app);

// Options shared by commands that take a config: `--config FILE` and trailing `key.sub=value` overrides.
struct ConfigOptions {
  std::string config_path;
  std::vector<std::string> overrides;
};
void add_config_options(CLI::App& command, ConfigOptions& options);

// The config of a command that takes one, all from its option tables (util/option_table.h): the defaults document
// (the schema), the keys of earlier versions, the reading of a resolved config onto the command's options (which
// checks every value) and the keys' descriptions. `fslam config` validates and describes with these.
struct CommandConfig {
  std::string name;
  std::string defaults_yaml;  // without the runtime section, which every command has
  std::vector<io::RenamedKey> renamed;
  std::function<void(const io::Config&)> validate;
  std::vector<util::OptionDoc> keys;  // without runtime.*
};
const CommandConfig& train_command_config();  // train_command.cpp
const CommandConfig& slam_command_config();   // slam_command.cpp

// Builds the resolved config of a command: runtime + its defaults, then --config, then the overrides; then applies
// the `runtime` section (threads, CPU block cache; logging is already set by main).
io::Config resolve_config(const CommandConfig& command, const ConfigOptions& options);

}  // namespace fslam::cli
