// A small JSON reader (RFC 8259 values: objects, arrays, strings, numbers, true, false, null) for reading back the
// files fslam writes (nerfstudio's transforms.json, stats.json); \uXXXX escapes outside ASCII are kept as '?'.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace fslam::base {

struct JsonValue {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  Type type = Type::kNull;
  bool boolean = false;
  double number = 0;
  std::string string;
  std::vector<JsonValue> array;
  std::vector<std::pair<std::string, JsonValue>> object;  // in the file's order

  // The member `key` of an object; throws fslam::Error naming `key` (and `context`) when absent or not an object.
  const JsonValue& at(const std::string& key, const std::string& context = "") const;
  bool has(const std::string& key) const;
  // The number / string held; throws naming `context` otherwise.
  double as_number(const std::string& context = "") const;
  const std::string& as_string(const std::string& context = "") const;
};

// Throws fslam::Error with the byte offset of the first syntax error; `source` names the text in messages.
JsonValue parse_json(const std::string& text, const std::string& source = "JSON");

}  // namespace fslam::base
