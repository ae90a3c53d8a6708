// Fuzz target: YAML configs and `key.sub=value` overrides (io/config.h) against the real schema of the runtime and
// model sections, and the model section reader (io/model_config.h, also what a model.fslam stores). The input holds
// a config file, kFileSeparator, then one override per line.
#include <sstream>

#include "fslam/io/config.h"
#include "fslam/io/model_config.h"
#include "fslam/io/runtime.h"
#include "fuzz_support.h"

namespace {

// Reads every key back through each typed getter, as the commands do.
void read_all(const fslam::io::Config& config, const std::string& key) {
  for (const std::string& child : config.keys(key)) {
    const std::string name = key.empty() ? child : key + "." + child;
    fslam::fuzz::expect_clean([&] { read_all(config, name); });
    fslam::fuzz::expect_clean([&] { config.get_bool(name); });
    fslam::fuzz::expect_clean([&] { config.get_int(name); });
    fslam::fuzz::expect_clean([&] { config.get_double(name); });
    fslam::fuzz::expect_clean([&] { config.get_string(name); });
    fslam::fuzz::expect_clean([&] { config.get_doubles(name); });
    fslam::fuzz::expect_clean([&] { config.get_strings(name); });
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fslam;
  const std::vector<std::string_view> parts = fuzz::split_files(data, size, 2);
  const std::filesystem::path path = fuzz::scratch_dir() / "config.yaml";
  fuzz::write_file(path, parts[0]);
  io::Config config(std::string(io::runtime_config_defaults()) + io::model_config_defaults(), "defaults");
  fuzz::expect_clean([&] { config.merge_file(path); });
  std::istringstream overrides{std::string(parts[1])};
  for (std::string line; std::getline(overrides, line);) {
    fuzz::expect_clean([&] { config.apply_override(line); });
  }
  fuzz::expect_clean([&] { read_all(config, ""); });
  fuzz::expect_clean([&] { config.dump(); });
  fuzz::expect_clean([&] { io::model_options_from_config(config); });
  fuzz::expect_clean([&] { io::model_options_from_yaml(std::string(parts[0]), "fuzz input"); });
  return 0;
}
