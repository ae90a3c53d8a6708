// `fslam config`: resolve and validate a config (defaults + file + overrides) and print or write it.
#include <iostream>
#include <memory>

#include "command.h"
#include "fslam/util/check.h"

namespace fslam::cli {

void add_config_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand("config", "validate a config and print the resolved YAML");
  auto options = std::make_shared<ConfigOptions>();
  auto output = std::make_shared<std::string>();
  add_config_options(*command, *options);
  command->add_option("--output", *output, "write the resolved config here (atomically) instead of printing it");
  command->callback([options, output] {
    const io::Config config = resolve_config("", "config", *options);
    if (output->empty()) {
      std::cout << config.dump();
    } else {
      config.write(*output);
    }
  });
}

}  // namespace fslam::cli
