#include "fslam/io/config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "fslam/base/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::io {
namespace {

enum class ScalarType { kBool, kInt, kFloat, kString };

ScalarType scalar_type(const YAML::Node& node) {
  const std::string& text = node.Scalar();
  if (node.Tag() == "!") return ScalarType::kString;  // quoted scalar
  bool as_bool = false;
  if (YAML::convert<bool>::decode(node, as_bool)) return ScalarType::kBool;
  int64_t as_int = 0;
  if (YAML::convert<int64_t>::decode(node, as_int)) return ScalarType::kInt;
  double as_double = 0.0;
  if (!text.empty() && YAML::convert<double>::decode(node, as_double)) return ScalarType::kFloat;
  return ScalarType::kString;
}

const char* type_name(ScalarType type) {
  switch (type) {
    case ScalarType::kBool:
      return "a boolean";
    case ScalarType::kInt:
      return "an integer";
    case ScalarType::kFloat:
      return "a number";
    case ScalarType::kString:
      return "a string";
  }
  return "?";
}

bool scalar_fits(ScalarType wanted, ScalarType given) {
  if (wanted == given || wanted == ScalarType::kString) return true;
  return wanted == ScalarType::kFloat && given == ScalarType::kInt;
}

std::string join_key(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

std::vector<std::string> split_key(const std::string& dotted_key) {
  std::vector<std::string> parts;
  std::stringstream stream(dotted_key);
  std::string part;
  while (std::getline(stream, part, '.')) {
    FSLAM_CHECK(!part.empty(), "config key '", dotted_key, "' has an empty component");
    parts.push_back(part);
  }
  FSLAM_CHECK(!parts.empty(), "empty config key");
  return parts;
}

// Checks that `value` may replace `schema` at `key`; throws naming the key and origin otherwise (and the new name
// of a renamed key).
void check_against_schema(const YAML::Node& schema, const YAML::Node& value, const std::string& key,
                          const std::string& origin, const std::vector<RenamedKey>& renamed) {
  if (schema.IsNull()) return;
  const std::string where = "config key '" + key + "' (" + origin + ")";
  if (schema.IsMap()) {
    FSLAM_CHECK(value.IsMap(), where, " must be a map of keys");
    for (const auto& item : value) {
      const std::string child_key = join_key(key, item.first.as<std::string>());
      const YAML::Node child_schema = schema[item.first.as<std::string>()];
      if (!child_schema.IsDefined()) {
        for (const RenamedKey& rename : renamed) {
          FSLAM_CHECK(rename.old_key != child_key, "config key '", child_key, "' (", origin, ") is now ",
                      rename.new_key);
        }
        throw Error("unknown config key '" + child_key + "' (" + origin + ")");
      }
      check_against_schema(child_schema, item.second, child_key, origin, renamed);
    }
    return;
  }
  if (schema.IsSequence()) {
    FSLAM_CHECK(value.IsSequence(), where, " must be a list");
    if (schema.size() > 0 && schema[0].IsScalar()) {
      const ScalarType wanted = scalar_type(schema[0]);
      for (const auto& element : value) {
        FSLAM_CHECK(element.IsScalar() && scalar_fits(wanted, scalar_type(element)), where, ": every element must be ",
                    type_name(wanted));
      }
    }
    return;
  }
  const ScalarType wanted = scalar_type(schema);
  FSLAM_CHECK(value.IsScalar(), where, " must be ", type_name(wanted));
  FSLAM_CHECK(scalar_fits(wanted, scalar_type(value)), where, " must be ", type_name(wanted), ", got '", value.Scalar(),
              "'");
}

// Writes `top` over `base`: maps merge key by key, everything else is replaced.
void overlay(YAML::Node base, const YAML::Node& top) {
  for (const auto& item : top) {
    const std::string name = item.first.as<std::string>();
    YAML::Node target = base[name];
    if (item.second.IsMap() && target.IsMap()) {
      overlay(target, item.second);
    } else {
      base[name] = YAML::Clone(item.second);
    }
  }
}

YAML::Node parse_yaml(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& error) {
    throw Error("malformed YAML in " + origin + " at line " + std::to_string(error.mark.line + 1) + ", column " +
                std::to_string(error.mark.column + 1) + ": " + error.msg);
  }
}

}  // namespace

struct Config::Impl {
  YAML::Node schema;
  YAML::Node values;
  std::string origin;
  std::vector<RenamedKey> renamed;

  YAML::Node find(const std::string& dotted_key) const {
    YAML::Node node = values;
    for (const std::string& part : split_key(dotted_key)) {
      if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
      const YAML::Node& lookup = node;  // const access never inserts a key
      const YAML::Node child = lookup[part];
      if (!child.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
      node.reset(child);  // rebinds; plain assignment would overwrite the node's value
    }
    return node;
  }

  YAML::Node require(const std::string& dotted_key) const {
    YAML::Node node = find(dotted_key);
    FSLAM_CHECK(node.IsDefined(), "config has no key '", dotted_key, "'");
    return node;
  }

  template <typename T>
  T as(const std::string& dotted_key, const char* what) const {
    const YAML::Node node = require(dotted_key);
    try {
      return node.as<T>();
    } catch (const YAML::Exception&) {
      throw Error("config key '" + dotted_key + "' is not " + what);
    }
  }
};

Config::Config(const std::string& defaults_yaml, const std::string& origin, std::vector<RenamedKey> renamed)
    : impl_(std::make_unique<Impl>()) {
  impl_->schema = parse_yaml(defaults_yaml, origin);
  if (impl_->schema.IsNull()) impl_->schema = YAML::Node(YAML::NodeType::Map);
  FSLAM_CHECK(impl_->schema.IsMap(), "the defaults (", origin, ") must be a YAML map");
  impl_->values = YAML::Clone(impl_->schema);
  impl_->origin = origin;
  impl_->renamed = std::move(renamed);
}

Config::~Config() = default;
Config::Config(const Config& other) : impl_(std::make_unique<Impl>()) {
  impl_->schema = YAML::Clone(other.impl_->schema);
  impl_->values = YAML::Clone(other.impl_->values);
  impl_->origin = other.impl_->origin;
  impl_->renamed = other.impl_->renamed;
}
Config& Config::operator=(const Config& other) {
  if (this != &other) {
    Config copy(other);
    std::swap(impl_, copy.impl_);
  }
  return *this;
}

void Config::merge_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in.good(), "cannot read config file '", path.string(), "'");
  std::stringstream text;
  text << in.rdbuf();
  merge_yaml(text.str(), "file '" + path.string() + "'");
}

void Config::merge_yaml(const std::string& yaml_text, const std::string& origin) {
  const YAML::Node document = parse_yaml(yaml_text, origin);
  if (document.IsNull()) return;  // an empty file changes nothing
  FSLAM_CHECK(document.IsMap(), origin, " must hold a YAML map of keys at its top level");
  try {
    check_against_schema(impl_->schema, document, "", origin, impl_->renamed);
    overlay(impl_->values, document);
  } catch (const YAML::Exception& error) {  // a key that is itself a map or a list
    throw Error("config in " + origin + " at line " + std::to_string(error.mark.line + 1) +
                ": a key that is not a plain name (" + error.msg + ")");
  }
}

void Config::apply_override(const std::string& assignment) {
  const size_t equals = assignment.find('=');
  FSLAM_CHECK(equals != std::string::npos && equals > 0, "override '", assignment,
              "' is not of the form key.sub=value");
  const std::string dotted_key = assignment.substr(0, equals);
  const std::string value_text = assignment.substr(equals + 1);
  const std::vector<std::string> parts = split_key(dotted_key);
  // Build the nested document {a: {b: value}} and merge it like a file.
  YAML::Node value =
      value_text.empty() ? YAML::Node(std::string()) : parse_yaml(value_text, "override '" + assignment + "'");
  for (auto part = parts.rbegin(); part != parts.rend(); ++part) {
    YAML::Node wrapper(YAML::NodeType::Map);
    wrapper[*part] = value;
    value = wrapper;
  }
  YAML::Emitter emitter;
  emitter << value;
  merge_yaml(emitter.c_str(), "command line override '" + assignment + "'");
}

void Config::apply_overrides(const std::vector<std::string>& assignments) {
  for (const std::string& assignment : assignments) apply_override(assignment);
}

bool Config::has(const std::string& dotted_key) const {
  return impl_->find(dotted_key).IsDefined();
}
bool Config::get_bool(const std::string& key) const {
  return impl_->as<bool>(key, "a boolean");
}
int64_t Config::get_int(const std::string& key) const {
  return impl_->as<int64_t>(key, "an integer");
}
// YAML reads `.nan` and `.inf` as numbers; no option means them, and range checks written as `x > 0` let `.inf`
// through (slam.motion_thresh=.inf ran to the end with one keyframe), so they are refused here, by key.
double Config::get_double(const std::string& key) const {
  const double value = impl_->as<double>(key, "a number");
  FSLAM_CHECK(std::isfinite(value), "config key '", key, "' must be a finite number, got ", value);
  return value;
}
std::string Config::get_string(const std::string& key) const {
  const YAML::Node node = impl_->require(key);
  if (node.IsNull()) return "";
  return impl_->as<std::string>(key, "a string");
}
std::vector<double> Config::get_doubles(const std::string& key) const {
  std::vector<double> values = impl_->as<std::vector<double>>(key, "a list of numbers");
  for (const double value : values) {
    FSLAM_CHECK(std::isfinite(value), "config key '", key, "' must hold finite numbers, got ", value);
  }
  return values;
}
std::vector<int64_t> Config::get_ints(const std::string& key) const {
  return impl_->as<std::vector<int64_t>>(key, "a list of integers");
}
std::vector<std::string> Config::get_strings(const std::string& key) const {
  return impl_->as<std::vector<std::string>>(key, "a list of strings");
}

std::vector<std::string> Config::keys(const std::string& dotted_key) const {
  const YAML::Node node = dotted_key.empty() ? impl_->values : impl_->require(dotted_key);
  FSLAM_CHECK(node.IsMap(), "config key '", dotted_key, "' is not a map");
  std::vector<std::string> names;
  for (const auto& item : node) names.push_back(item.first.as<std::string>());
  return names;
}

std::string Config::dump() const {
  YAML::Emitter emitter;
  emitter << impl_->values;
  return std::string(emitter.c_str()) + "\n";
}

void Config::write(const std::filesystem::path& path) const {
  base::write_file_atomic(path, dump());
}

}  // namespace fslam::io
