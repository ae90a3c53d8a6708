#include <spdlog/spdlog.h>

#include "command.h"
#include "fslam/io/cpu_block_cache.h"
#include "fslam/io/runtime.h"

namespace fslam::cli {

void add_config_options(CLI::App& command, ConfigOptions& options) {
  command.add_option("--config", options.config_path, "YAML config file")->check(CLI::ExistingFile);
  command.add_option("overrides", options.overrides, "config overrides, key.sub=value");
}

io::Config resolve_config(const std::string& defaults_yaml, const std::string& command_name,
                          const ConfigOptions& options) {
  io::Config config(std::string(io::runtime_config_defaults()) + defaults_yaml, "defaults of '" + command_name + "'");
  if (!options.config_path.empty()) config.merge_file(options.config_path);
  config.apply_overrides(options.overrides);
  const int threads = io::configure_threads(config.get_int("runtime.threads"));
  io::configure_cpu_block_cache(config.get_int("runtime.cpu_cache_mb") * (int64_t{1} << 20));
  spdlog::debug("{}: {} intra-op threads", command_name, threads);
  return config;
}

}  // namespace fslam::cli
