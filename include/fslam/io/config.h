// Hierarchical configuration: YAML files plus `key.sub=value` overrides, validated against a schema of defaults.
//
// A Config starts from a defaults document (YAML text) that lists every accepted key with its default value; the
// default's YAML kind (map, sequence, scalar) and scalar type (bool, integer, float, string) define what a file or
// an override may put there. Merging a file or an override that names a key the defaults do not have, or gives a
// value of the wrong type, throws fslam::Error naming the key and the file (or "command line"). A default of `~`
// (null) accepts any value. A key of an earlier version (RenamedKey) is an error that names its replacement. The
// defaults of a command come from its option table (util/option_table.h), which reads the resolved config through
// the OptionValues interface. The resolved config is written next to a run's outputs with write().
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "fslam/util/option_values.h"

namespace fslam::io {

// A key a config no longer has; `new_key` says what replaced it.
struct RenamedKey {
  std::string old_key;
  std::string new_key;
};

class Config final : public util::OptionValues {
 public:
  // `defaults_yaml`: the schema and default values; `origin` names it in errors (e.g. "defaults of 'slam'").
  Config(const std::string& defaults_yaml, const std::string& origin, std::vector<RenamedKey> renamed = {});
  ~Config() override;
  Config(const Config& other);
  Config& operator=(const Config& other);

  // Merges a YAML file onto the current values (maps recursively, sequences and scalars replaced).
  void merge_file(const std::filesystem::path& path);
  // Merges YAML text; `origin` names it in errors.
  void merge_yaml(const std::string& yaml_text, const std::string& origin);
  // Applies one `dotted.key=value` assignment; the value is parsed as YAML (`a=[1, 2]`, `b=true`, `c=0.5`).
  void apply_override(const std::string& assignment);
  void apply_overrides(const std::vector<std::string>& assignments);

  bool has(const std::string& dotted_key) const;
  // Typed access; throws fslam::Error naming the key when it is missing or not convertible.
  bool get_bool(const std::string& dotted_key) const override;
  int64_t get_int(const std::string& dotted_key) const override;
  double get_double(const std::string& dotted_key) const override;
  std::string get_string(const std::string& dotted_key) const override;
  std::vector<double> get_doubles(const std::string& dotted_key) const override;
  std::vector<int64_t> get_ints(const std::string& dotted_key) const override;
  std::vector<std::string> get_strings(const std::string& dotted_key) const;
  // Names of the children of a map key ("" for the root), in document order.
  std::vector<std::string> keys(const std::string& dotted_key = "") const;

  // The resolved config as YAML text.
  std::string dump() const;
  // Writes dump() to `path` atomically (temporary file + rename).
  void write(const std::filesystem::path& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fslam::io
