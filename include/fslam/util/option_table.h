// Options as data: one table per options struct lists each config key with its field, default, constraint and a
// one-line doc. From the table come the YAML schema with the defaults (the document io::Config checks files and
// overrides against), the mapping of a resolved config onto the struct (read), validation (check: the first broken
// constraint, naming the full key, its value and the constraint) and `fslam config --describe` (describe).
//
// Defaults are those of a default-constructed struct: the struct's initialisers are the one place a default is
// written. A table nests the tables of its members under a key prefix (add_table), possibly only some of their keys
// (a call site that sets the others itself). Rules (add_rule) check what involves several fields.
//
// Header-only and standard-library-only so that core structs (ba::BaOptions, slam::SlamOptions) validate through
// their own table in core-only builds; values are read through util::OptionValues (io::Config implements it).
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "fslam/util/check.h"
#include "fslam/util/option_values.h"

namespace fslam::util {

// ---- Values as YAML text -----------------------------------------------------------------------------------------

// The shortest decimal text that reads back as exactly `value`, always with a '.' (also before an exponent), so that
// YAML (and io::Config's schema) types it as a number rather than an integer.
inline std::string option_text(double value) {
  char text[40];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(text, sizeof(text), "%.*g", digits, value);
    if (std::strtod(text, nullptr) == value) break;
  }
  std::string result = text;
  if (result.find_first_of(".n") != std::string::npos) return result;  // has a point, or is nan/inf
  const size_t exponent = result.find('e');
  return exponent == std::string::npos ? result + ".0" : result.insert(exponent, ".0");
}
inline std::string option_text(bool value) {
  return value ? "true" : "false";
}
template <typename Int, std::enable_if_t<std::is_integral_v<Int> && !std::is_same_v<Int, bool>, int> = 0>
std::string option_text(Int value) {
  return std::to_string(value);
}
// Plain when YAML reads it back as this string; double-quoted otherwise (empty, a number, a boolean word, ...).
inline std::string option_text(const std::string& value) {
  static const char* const kReserved[] = {"true", "false", "yes", "no", "on", "off", "null", "y", "n", "~"};
  bool plain = !value.empty() && (std::isalpha(static_cast<unsigned char>(value[0])) || value[0] == '_' ||
                                  value[0] == '/' || value[0] == '.');
  for (const char c : value)
    plain = plain && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/' || c == '.' || c == '-');
  std::string lower = value;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* reserved : kReserved) plain = plain && lower != reserved;
  if (plain) return value;
  std::string quoted = "\"";
  for (const char c : value) quoted += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return quoted + "\"";
}
inline std::string option_text(const std::filesystem::path& value) {
  return option_text(value.string());
}
template <typename T>
std::string option_text(const std::vector<T>& values) {
  std::string text = "[";
  for (size_t k = 0; k < values.size(); ++k) text += (k > 0 ? ", " : "") + option_text(values[k]);
  return text + "]";
}
template <size_t N>
std::string option_text(const std::optional<std::array<double, N>>& value) {
  return value ? option_text(std::vector<double>(value->begin(), value->end())) : "[]";
}

// ---- Reading one value -------------------------------------------------------------------------------------------

inline void read_option(const OptionValues& values, const std::string& key, bool& out) {
  out = values.get_bool(key);
}
inline void read_option(const OptionValues& values, const std::string& key, double& out) {
  out = values.get_double(key);
}
template <typename Int, std::enable_if_t<std::is_integral_v<Int> && !std::is_same_v<Int, bool>, int> = 0>
void read_option(const OptionValues& values, const std::string& key, Int& out) {
  const int64_t value = values.get_int(key);
  FSLAM_CHECK(value >= static_cast<int64_t>(std::numeric_limits<Int>::min()) &&
                  (value < 0 || static_cast<uint64_t>(value) <= static_cast<uint64_t>(std::numeric_limits<Int>::max())),
              "config key '", key, "' is out of range: ", value);
  out = static_cast<Int>(value);
}
inline void read_option(const OptionValues& values, const std::string& key, std::string& out) {
  out = values.get_string(key);
}
inline void read_option(const OptionValues& values, const std::string& key, std::filesystem::path& out) {
  out = values.get_string(key);
}
inline void read_option(const OptionValues& values, const std::string& key, std::vector<int64_t>& out) {
  out = values.get_ints(key);
}
inline void read_option(const OptionValues& values, const std::string& key, std::vector<double>& out) {
  out = values.get_doubles(key);
}
template <size_t N>
void read_option(const OptionValues& values, const std::string& key, std::optional<std::array<double, N>>& out) {
  const std::vector<double> list = values.get_doubles(key);
  FSLAM_CHECK(list.empty() || list.size() == N, "config key '", key, "' must be [] or ", N, " numbers, got ",
              list.size(), " values");
  out.reset();
  if (!list.empty()) {
    out.emplace();
    std::copy(list.begin(), list.end(), out->begin());
  }
}

// ---- Type names for --describe -----------------------------------------------------------------------------------

template <typename T>
struct OptionType;
template <>
struct OptionType<bool> {
  static std::string name() { return "boolean"; }
};
template <>
struct OptionType<double> {
  static std::string name() { return "number"; }
};
template <>
struct OptionType<std::string> {
  static std::string name() { return "string"; }
};
template <>
struct OptionType<std::filesystem::path> {
  static std::string name() { return "path"; }
};
template <>
struct OptionType<std::vector<int64_t>> {
  static std::string name() { return "list of integers"; }
};
template <>
struct OptionType<std::vector<double>> {
  static std::string name() { return "list of numbers"; }
};
template <size_t N>
struct OptionType<std::optional<std::array<double, N>>> {
  static std::string name() { return "[] or " + std::to_string(N) + " numbers"; }
};
template <typename T>
struct OptionType {  // the integers
  static_assert(std::is_integral_v<T>, "an option table holds booleans, integers, numbers, strings, paths and lists");
  static std::string name() { return "integer"; }
};

// ---- Constraints -------------------------------------------------------------------------------------------------

// What a value must satisfy: `text` completes "<key> must be ...", `test(value)` decides. The tests are generic so
// that `at_least(1)` serves an int64_t field and a double one alike.
template <typename Test>
struct Constraint {
  std::string text;
  Test test;
  template <typename T>
  bool operator()(const T& value) const {
    return test(value);
  }
};
template <typename Test>
Constraint<Test> make_constraint(std::string text, Test test) {
  return {std::move(text), std::move(test)};
}

// Any value of the type (the default of OptionTable::add).
inline auto any_value() {
  return make_constraint("", [](const auto&) { return true; });
}
// An infinite number satisfies no bound: a struct filled in code is held to what a config may say (io::Config
// refuses .inf and .nan by key).
template <typename T>
bool is_finite_number(const T& value) {
  if constexpr (std::is_floating_point_v<T>) {
    return std::isfinite(value);
  } else {
    return true;
  }
}
template <typename B>
auto at_least(B bound) {
  return make_constraint(">= " + option_text(bound),
                         [bound](const auto& value) { return is_finite_number(value) && value >= bound; });
}
template <typename B>
auto greater_than(B bound) {
  return make_constraint("> " + option_text(bound),
                         [bound](const auto& value) { return is_finite_number(value) && value > bound; });
}
template <typename B>
auto in_range(B low, B high) {
  return make_constraint("in [" + option_text(low) + ", " + option_text(high) + "]", [low, high](const auto& value) {
    return is_finite_number(value) && value >= low && value <= high;
  });
}
// Intervals with an open end: (low, high], [low, high) and (low, high).
template <typename B>
auto above_and_at_most(B low, B high) {
  return make_constraint("in (" + option_text(low) + ", " + option_text(high) + "]", [low, high](const auto& value) {
    return is_finite_number(value) && value > low && value <= high;
  });
}
template <typename B>
auto at_least_and_below(B low, B high) {
  return make_constraint("in [" + option_text(low) + ", " + option_text(high) + ")", [low, high](const auto& value) {
    return is_finite_number(value) && value >= low && value < high;
  });
}
template <typename B>
auto strictly_between(B low, B high) {
  return make_constraint("in (" + option_text(low) + ", " + option_text(high) + ")", [low, high](const auto& value) {
    return is_finite_number(value) && value > low && value < high;
  });
}
// A positive integer that `factor` divides (image sizes of the 1/8 feature grid).
inline auto positive_multiple_of(int64_t factor) {
  return make_constraint("a positive multiple of " + std::to_string(factor),
                         [factor](const auto& value) { return value > 0 && value % factor == 0; });
}
// Every element of a list satisfies `element`.
template <typename Test>
auto each(Constraint<Test> element) {
  return make_constraint("a list of values " + element.text, [element](const auto& values) {
    return std::all_of(values.begin(), values.end(), [&](const auto& value) { return element(value); });
  });
}

// ---- The table ---------------------------------------------------------------------------------------------------

// One key of `fslam config --describe`.
struct OptionDoc {
  std::string key;
  std::string type;           // "integer", "number", "list of integers", "cover | stretch | area", ...
  std::string default_value;  // YAML text
  std::string constraint;     // "" when any value of the type is accepted
  std::string doc;
};

inline std::string join_option_key(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : key.empty() ? prefix : prefix + "." + key;
}

template <typename Options>
class OptionTable {
 public:
  // One key, type-erased over the field.
  struct Row {
    std::string key, type, constraint, doc;
    std::function<std::string(const Options&)> value;  // the field as YAML text
    std::function<void(const OptionValues&, const std::string& full_key, Options&)> read;
    std::function<bool(const Options&)> holds;  // the constraint
  };
  // A rule over several fields: "" when it holds, else the message; `key` turns a key of this table into the full
  // key, for the message.
  using KeyOf = std::function<std::string(const std::string&)>;
  using Rule = std::function<std::string(const Options&, const KeyOf& key)>;

  // A field given by member pointer (`&Options::steps`) or by an accessor `T& (Options&)` (a member of a member),
  // with a constraint (at_least(1), in_range(0.0, 1.0), ...; any value by default).
  template <typename Field, typename C = decltype(any_value()),
            typename T = std::decay_t<decltype(std::declval<Field>()(std::declval<Options&>()))>>
  OptionTable& add(const std::string& key, Field field, const std::string& doc, C constraint = any_value()) {
    Row row;
    row.key = key;
    row.type = OptionType<T>::name();
    row.constraint = constraint.text;
    row.doc = doc;
    row.value = [field](const Options& o) { return option_text(field(const_cast<Options&>(o))); };
    row.read = [field](const OptionValues& values, const std::string& full_key, Options& o) {
      read_option(values, full_key, field(o));
    };
    row.holds = [field, constraint](const Options& o) { return constraint(field(const_cast<Options&>(o))); };
    return push(std::move(row));
  }
  template <typename T, typename C = decltype(any_value())>
  OptionTable& add(const std::string& key, T Options::*member, const std::string& doc, C constraint = any_value()) {
    return add(key, member_access(member), doc, std::move(constraint));
  }

  // An enumeration written as one of `names` (the first name of a value is the one written).
  template <typename Field, typename E = std::decay_t<decltype(std::declval<Field>()(std::declval<Options&>()))>>
  OptionTable& add_enum(const std::string& key, Field field, std::vector<std::pair<std::string, E>> names,
                        const std::string& doc) {
    Row row;
    row.key = key;
    for (const auto& [name, value] : names) row.type += (row.type.empty() ? "" : " | ") + name;
    row.doc = doc;
    row.value = [field, names](const Options& o) {
      for (const auto& [name, value] : names)
        if (value == field(const_cast<Options&>(o))) return option_text(name);
      return std::string("?");
    };
    row.read = [field, names, type = row.type](const OptionValues& values, const std::string& full_key, Options& o) {
      const std::string given = values.get_string(full_key);
      for (const auto& [name, value] : names) {
        if (name == given) {
          field(o) = value;
          return;
        }
      }
      throw Error("config key '" + full_key + "' must be " + type + ", got '" + given + "'");
    };
    row.holds = [](const Options&) { return true; };
    return push(std::move(row));
  }
  template <typename E>
  OptionTable& add_enum(const std::string& key, E Options::*member, std::vector<std::pair<std::string, E>> names,
                        const std::string& doc) {
    return add_enum(key, member_access(member), std::move(names), doc);
  }

  // The rows and rules of `sub` under `prefix` ("" flattens them into this level); `only`: just these keys of sub.
  template <typename Field, typename Sub = std::decay_t<decltype(std::declval<Field>()(std::declval<Options&>()))>>
  OptionTable& add_table(const std::string& prefix, Field field, const OptionTable<Sub>& sub,
                         const std::vector<std::string>& only = {}) {
    for (const std::string& key : only) {
      FSLAM_CHECK(std::any_of(sub.rows().begin(), sub.rows().end(),
                              [&](const typename OptionTable<Sub>::Row& row) { return row.key == key; }),
                  "option table: no key '", key, "' to take under '", prefix, "'");
    }
    std::vector<std::pair<std::string, std::string>> keys;  // in sub's order
    for (const typename OptionTable<Sub>::Row& sub_row : sub.rows()) {
      if (only.empty() || std::find(only.begin(), only.end(), sub_row.key) != only.end())
        keys.emplace_back(join_option_key(prefix, sub_row.key), sub_row.key);
    }
    adopt_rows(field, sub, keys, "under '" + prefix + "'");
    adopt_rules(field, sub, [prefix](const std::string& sub_key) { return join_option_key(prefix, sub_key); });
    return *this;
  }
  // Keys of `sub` under other names, in the order given: {"train.lr", "max_lr"} makes sub's `max_lr` this table's
  // `train.lr`, with its type, constraint and doc. A table may take the keys of one sub table in several calls (to
  // keep its own order); add_renamed_rules takes sub's rules once.
  template <typename Field, typename Sub = std::decay_t<decltype(std::declval<Field>()(std::declval<Options&>()))>>
  OptionTable& add_renamed(Field field, const OptionTable<Sub>& sub,
                           const std::vector<std::pair<std::string, std::string>>& keys) {
    adopt_rows(field, sub, keys, "to rename");
    return *this;
  }
  // The rules of `sub`, their keys named as `keys` renames them (a key not renamed keeps sub's name).
  template <typename Field, typename Sub = std::decay_t<decltype(std::declval<Field>()(std::declval<Options&>()))>>
  OptionTable& add_renamed_rules(Field field, const OptionTable<Sub>& sub,
                                 const std::vector<std::pair<std::string, std::string>>& keys) {
    adopt_rules(field, sub, [keys](const std::string& sub_key) {
      for (const auto& [key, renamed] : keys)
        if (renamed == sub_key) return key;
      return sub_key;
    });
    return *this;
  }
  template <typename Sub>
  OptionTable& add_table(const std::string& prefix, Sub Options::*member, const OptionTable<Sub>& sub,
                         const std::vector<std::string>& only = {}) {
    return add_table(prefix, member_access(member), sub, only);
  }
  template <typename Sub>
  OptionTable& add_renamed(Sub Options::*member, const OptionTable<Sub>& sub,
                           const std::vector<std::pair<std::string, std::string>>& keys) {
    return add_renamed(member_access(member), sub, keys);
  }
  template <typename Sub>
  OptionTable& add_renamed_rules(Sub Options::*member, const OptionTable<Sub>& sub,
                                 const std::vector<std::pair<std::string, std::string>>& keys) {
    return add_renamed_rules(member_access(member), sub, keys);
  }

  OptionTable& add_rule(Rule rule) {
    rules_.push_back(std::move(rule));
    return *this;
  }

  const std::vector<Row>& rows() const { return rows_; }
  const std::vector<Rule>& rules() const { return rules_; }

  // Reads every key of the table below `prefix` onto `options` (keys a caller leaves out of a table keep their
  // value), then checks them.
  void read(const OptionValues& values, Options& options, const std::string& prefix = "") const {
    for (const Row& row : rows_) row.read(values, join_option_key(prefix, row.key), options);
    check(options, prefix);
  }
  Options read(const OptionValues& values, const std::string& prefix = "") const {
    Options options{};
    read(values, options, prefix);
    return options;
  }

  // Throws fslam::Error "<key> must be <constraint>, got <value>" for the first broken constraint, or a rule's
  // message.
  void check(const Options& options, const std::string& prefix = "") const {
    for (const Row& row : rows_) {
      FSLAM_CHECK(row.holds(options), join_option_key(prefix, row.key), " must be ", row.constraint, ", got ",
                  row.value(options));
    }
    const KeyOf key = [&](const std::string& k) { return join_option_key(prefix, k); };
    for (const Rule& rule : rules_) {
      const std::string message = rule(options, key);
      FSLAM_CHECK(message.empty(), message);
    }
  }

  // Every key with its type, value in `options` (the defaults unless given), constraint and doc.
  std::vector<OptionDoc> describe(const Options& options = Options{}, const std::string& prefix = "") const {
    std::vector<OptionDoc> docs;
    for (const Row& row : rows_)
      docs.push_back({join_option_key(prefix, row.key), row.type, row.value(options), row.constraint, row.doc});
    return docs;
  }

  // The table as a YAML document of nested maps: each key with its value in `options` and its doc as a comment.
  std::string yaml(const Options& options = Options{}, const std::string& prefix = "") const {
    std::string text;
    std::vector<std::string> open;  // the maps the previous key is in
    std::vector<std::string> closed;
    for (const Row& row : rows_) {
      std::vector<std::string> parts = split(join_option_key(prefix, row.key));
      const std::string leaf = parts.back();
      parts.pop_back();
      size_t shared = 0;
      while (shared < open.size() && shared < parts.size() && open[shared] == parts[shared]) ++shared;
      for (size_t k = shared; k < open.size(); ++k) closed.push_back(path_of(open, k));
      open.resize(shared);
      for (size_t k = shared; k < parts.size(); ++k) {
        open.push_back(parts[k]);
        FSLAM_CHECK(std::find(closed.begin(), closed.end(), path_of(open, k)) == closed.end(),
                    "option table: the keys of '", path_of(open, k), "' are not together");
        text += std::string(2 * k, ' ') + parts[k] + ":\n";
      }
      std::string line = std::string(2 * parts.size(), ' ') + leaf + ": " + row.value(options);
      if (!row.doc.empty()) line += std::string(line.size() < 27 ? 28 - line.size() : 1, ' ') + "# " + row.doc;
      text += line + "\n";
    }
    return text;
  }

 private:
  // Rows of `sub` as this table's: keys[k] = {this table's key, sub's key}.
  template <typename Field, typename Sub>
  void adopt_rows(Field field, const OptionTable<Sub>& sub,
                  const std::vector<std::pair<std::string, std::string>>& keys, const std::string& context) {
    for (const auto& [key, sub_key] : keys) {
      const auto sub_row = std::find_if(sub.rows().begin(), sub.rows().end(),
                                        [&](const typename OptionTable<Sub>::Row& row) { return row.key == sub_key; });
      FSLAM_CHECK(sub_row != sub.rows().end(), "option table: no key '", sub_key, "' to take ", context);
      Row row;
      row.key = key;
      row.type = sub_row->type;
      row.constraint = sub_row->constraint;
      row.doc = sub_row->doc;
      row.value = [field, f = sub_row->value](const Options& o) { return f(field(const_cast<Options&>(o))); };
      row.read = [field, f = sub_row->read](const OptionValues& values, const std::string& full_key, Options& o) {
        f(values, full_key, field(o));
      };
      row.holds = [field, f = sub_row->holds](const Options& o) { return f(field(const_cast<Options&>(o))); };
      push(std::move(row));
    }
  }
  // Rules of `sub` over this table's field, their keys named through `key_of_sub_key`.
  template <typename Field, typename Sub, typename KeyOfSubKey>
  void adopt_rules(Field field, const OptionTable<Sub>& sub, KeyOfSubKey key_of_sub_key) {
    for (const typename OptionTable<Sub>::Rule& sub_rule : sub.rules()) {
      rules_.push_back([field, key_of_sub_key, sub_rule](const Options& o, const KeyOf& key) {
        return sub_rule(field(const_cast<Options&>(o)),
                        [&](const std::string& sub_key) { return key(key_of_sub_key(sub_key)); });
      });
    }
  }
  template <typename T>
  static auto member_access(T Options::*member) {
    return [member](Options& o) -> T& { return o.*member; };
  }
  static std::vector<std::string> split(const std::string& key) {
    std::vector<std::string> parts;
    size_t begin = 0;
    for (size_t dot = key.find('.'); dot != std::string::npos; begin = dot + 1, dot = key.find('.', begin))
      parts.push_back(key.substr(begin, dot - begin));
    parts.push_back(key.substr(begin));
    return parts;
  }
  static std::string path_of(const std::vector<std::string>& parts, size_t last) {
    std::string path;
    for (size_t k = 0; k <= last; ++k) path = join_option_key(path, parts[k]);
    return path;
  }
  OptionTable& push(Row row) {
    FSLAM_CHECK(std::none_of(rows_.begin(), rows_.end(), [&](const Row& r) { return r.key == row.key; }),
                "option table: key '", row.key, "' twice");
    rows_.push_back(std::move(row));
    return *this;
  }

  std::vector<Row> rows_;
  std::vector<Rule> rules_;
};

}  // namespace fslam::util
