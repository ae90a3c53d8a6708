#include <spdlog/spdlog.h>

#include "command.h"
#include "fslam/io/runtime.h"

namespace fslam::cli {

void add_config_options(CLI::App& command, ConfigOptions& options) {
  command.add_option("--config", options.config_path, "YAML config file")->check(CLI::ExistingFile);
  command.add_option("overrides", options.overrides, "config overrides, key.sub=value");
}

io::Config resolve_config(const CommandConfig& command, const ConfigOptions& options) {
  io::Config config(io::runtime_config_defaults() + command.defaults_yaml, "defaults of '" + command.name + "'",
                    command.renamed);
  if (!options.config_path.empty()) config.merge_file(options.config_path);
  config.apply_overrides(options.overrides);
  const int threads = io::apply_runtime_options(io::runtime_options_table().read(config));
  spdlog::debug("{}: {} intra-op threads", command.name, threads);
  return config;
}

}  // namespace fslam::cli
