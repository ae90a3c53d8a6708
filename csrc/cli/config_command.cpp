// `fslam config [--for train|slam] [--config F] [overrides] [--redundant | --describe]`: resolve and validate a config
// (defaults + file + overrides) against the option tables of the command it is for (types, then every value's
// constraint), and print or write it; --redundant lists the keys of F that only repeat a default (configs/*.yaml
// hold what differs from the defaults, and nothing else); --describe prints every key with its default and doc.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <iostream>
#include <memory>
#include <set>
#include <vector>

#include "command.h"
#include "fslam/io/runtime.h"
#include "fslam/util/check.h"
#include "fslam/util/option_table.h"

namespace fslam::cli {
namespace {

// The commands that take a config; a config that sets only runtime.* is checked against runtime_only.
std::vector<const CommandConfig*> command_configs() {
  return {&train_command_config(), &slam_command_config()};
}

const CommandConfig& runtime_only() {
  static const CommandConfig command{"config", "", {}, [](const io::Config&) {}, {}};
  return command;
}

std::set<std::string> top_level_sections(const io::Config& config) {
  const std::vector<std::string> keys = config.keys();
  return {keys.begin(), keys.end()};
}

// The sections the user's file and overrides set, runtime aside. A file that does not parse sets none here:
// Config::merge_file then reports it with its line.
std::set<std::string> user_sections(const ConfigOptions& options) {
  std::set<std::string> sections;
  if (!options.config_path.empty()) {
    try {
      const YAML::Node root = YAML::LoadFile(options.config_path);
      if (root.IsMap()) {
        for (const auto& entry : root) sections.insert(entry.first.Scalar());
      }
    } catch (const YAML::Exception&) {
    }
  }
  for (const std::string& assignment : options.overrides) sections.insert(assignment.substr(0, assignment.find('.')));
  sections.erase("runtime");
  return sections;
}

// `for_command` empty: the command whose schema has every section the user sets (only runtime: none). No schema
// with all of them: the one with the most, so that the error names the key that is wrong in it.
const CommandConfig& choose_command(const std::string& for_command, const ConfigOptions& options) {
  if (!for_command.empty()) {
    for (const CommandConfig* command : command_configs()) {
      if (command->name == for_command) return *command;
    }
    throw Error("fslam config: --for '" + for_command + "': use train or slam");
  }
  const std::set<std::string> wanted = user_sections(options);
  if (wanted.empty()) return runtime_only();
  std::vector<std::string> complete;
  const CommandConfig* best = nullptr;
  size_t best_shared = 0;
  for (const CommandConfig* command : command_configs()) {
    const std::set<std::string> has = top_level_sections(io::Config(command->defaults_yaml, "defaults"));
    const size_t shared =
        std::count_if(wanted.begin(), wanted.end(), [&](const std::string& s) { return has.count(s); });
    if (shared == wanted.size()) complete.push_back(command->name);
    if (shared > best_shared) best_shared = shared, best = command;
  }
  FSLAM_CHECK(complete.size() <= 1, "fslam config: the config's sections fit the schemas of " + complete[0] + " and " +
                                        complete[1] + ": say which with --for");
  return best ? *best : runtime_only();
}

// `fslam config --describe`: a Markdown table of every key (runtime's, then the command's) with its type, default,
// constraint and doc.
void describe(const CommandConfig& command) {
  std::vector<util::OptionDoc> keys = io::runtime_options_table().describe();
  keys.insert(keys.end(), command.keys.begin(), command.keys.end());
  const auto cell = [](const std::string& text) {  // a '|' inside a cell would end it
    std::string escaped;
    for (const char c : text) escaped += c == '|' ? std::string("\\|") : std::string(1, c);
    return escaped;
  };
  std::cout << "| key | type | default | constraint | doc |\n|---|---|---|---|---|\n";
  for (const util::OptionDoc& key : keys) {
    std::cout << "| `" << key.key << "` | " << cell(key.type) << " | `" << key.default_value << "` | "
              << cell(key.constraint) << " | " << cell(key.doc) << " |\n";
  }
}

// Scalars are equal as text or, both numbers, as values ("4.0" and "4"); sequences element by element.
bool same_value(const YAML::Node& a, const YAML::Node& b) {
  if (a.IsScalar() && b.IsScalar()) {
    if (a.Scalar() == b.Scalar()) return true;
    try {
      return a.as<double>() == b.as<double>();
    } catch (const YAML::Exception&) {
      return false;
    }
  }
  if (a.IsSequence() && b.IsSequence()) {
    if (a.size() != b.size()) return false;
    for (std::size_t k = 0; k < a.size(); ++k)
      if (!same_value(a[k], b[k])) return false;
    return true;
  }
  return a.IsNull() && b.IsNull();
}

// The keys of `node` below `prefix` whose value equals the one `defaults` has at the same key.
void find_redundant(const YAML::Node& node, const YAML::Node& defaults, const std::string& prefix,
                    std::vector<std::string>& out) {
  for (const auto& entry : node) {
    const std::string key = prefix + entry.first.Scalar();
    const YAML::Node value = entry.second;
    const YAML::Node reference = defaults.IsMap() ? defaults[entry.first.Scalar()] : YAML::Node();
    if (!reference.IsDefined()) continue;  // not in the schema: resolve_config has reported it already
    if (value.IsMap()) {
      find_redundant(value, reference, key + ".", out);
    } else if (same_value(value, reference)) {
      out.push_back(key + ": " + YAML::Dump(value));
    }
  }
}

}  // namespace

void add_config_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand(
      "config", "validate a config against its command's schema (train, slam, or runtime only) and print it resolved");
  auto options = std::make_shared<ConfigOptions>();
  auto output = std::make_shared<std::string>();
  auto for_command = std::make_shared<std::string>();
  add_config_options(*command, *options);
  command->add_option("--output", *output, "write the resolved config here (atomically) instead of printing it");
  command->add_option("--for", *for_command,
                      "the command whose schema applies: train or slam (default: the one whose sections the config "
                      "uses; runtime only when it sets nothing else)");
  auto redundant = std::make_shared<bool>(false);
  command->add_flag("--redundant", *redundant,
                    "list the keys of --config that repeat their default and fail when there are any (print nothing "
                    "else)");
  auto describe_keys = std::make_shared<bool>(false);
  command->add_flag("--describe", *describe_keys,
                    "print every key of the command's config (with --for, or the one --config is for) as a Markdown "
                    "table: type, default, constraint, doc");
  command->callback([options, output, for_command, redundant, describe_keys] {
    const CommandConfig& chosen = choose_command(*for_command, *options);
    const io::Config config = resolve_config(chosen, *options);
    chosen.validate(config);
    if (*describe_keys) {
      describe(chosen);
      return;
    }
    if (*redundant) {
      FSLAM_CHECK(!options->config_path.empty(), "fslam config --redundant: give the file to check with --config");
      std::vector<std::string> keys;
      const YAML::Node defaults = YAML::Load(io::runtime_config_defaults() + chosen.defaults_yaml);
      find_redundant(YAML::LoadFile(options->config_path), defaults, "", keys);
      for (const std::string& key : keys) std::cout << key << "\n";
      FSLAM_CHECK(keys.empty(), options->config_path, ": ", keys.size(), " key(s) repeat their default (",
                  keys.front().substr(0, keys.front().find(':')), (keys.size() > 1 ? ", ..." : ""),
                  "): a config holds what differs from the defaults (fslam config --for <command> prints them)");
      return;
    }
    if (output->empty()) {
      std::cout << config.dump();
    } else {
      config.write(*output);
    }
  });
}

}  // namespace fslam::cli
