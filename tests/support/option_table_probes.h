// Checks an option table's stated constraints (util/option_table.h) against the validation its struct really does:
// for every key with a constraint, a value just outside each bound the constraint text states is refused with the
// key and that text named, and a value just inside is accepted, by the table and by the struct's own check. The
// probes come from the text `fslam config --describe` prints, so a bound that the text and a hand-written check
// state differently fails here.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "fslam/io/config.h"
#include "fslam/util/check.h"
#include "fslam/util/option_table.h"

namespace fslam::testing {

// A value as config text and whether the constraint admits it.
struct ConstraintProbe {
  std::string text;
  bool admitted;
};

// The values just inside and just outside every bound of `constraint` (the text after "must be"), for a key of
// `type` ("integer", "number", "list of integers", "list of numbers"). Fails the test on a text it cannot read.
inline std::vector<ConstraintProbe> constraint_probes(const std::string& constraint, const std::string& type) {
  const bool list = type.rfind("list of ", 0) == 0;
  const bool integer = type == "integer" || type == "list of integers";
  std::string text = constraint;
  if (list) {
    const std::string each = "a list of values ";
    EXPECT_EQ(text.rfind(each, 0), 0u) << "a list's constraint: " << constraint;
    text = text.substr(each.size());
  }
  const auto below = [&](double v) { return integer ? v - 1 : std::nextafter(v, -INFINITY); };
  const auto above = [&](double v) { return integer ? v + 1 : std::nextafter(v, INFINITY); };
  std::vector<std::pair<double, bool>> values;
  const auto lower = [&](double bound, bool closed) {
    values.push_back({closed ? bound : above(bound), true});
    values.push_back({closed ? below(bound) : bound, false});
  };
  const auto upper = [&](double bound, bool closed) {
    values.push_back({closed ? bound : below(bound), true});
    values.push_back({closed ? above(bound) : bound, false});
  };
  const std::string multiple = "a positive multiple of ";
  if (text.rfind(">= ", 0) == 0) {
    lower(std::strtod(text.c_str() + 3, nullptr), true);
  } else if (text.rfind("> ", 0) == 0) {
    lower(std::strtod(text.c_str() + 2, nullptr), false);
  } else if (text.rfind("in ", 0) == 0 && text.size() > 5) {
    const size_t comma = text.find(", ");
    EXPECT_NE(comma, std::string::npos) << "an interval: " << constraint;
    lower(std::strtod(text.c_str() + 4, nullptr), text[3] == '[');
    upper(std::strtod(text.c_str() + comma + 2, nullptr), text.back() == ']');
  } else if (text.rfind(multiple, 0) == 0) {
    const double factor = std::strtod(text.c_str() + multiple.size(), nullptr);
    values = {{factor, true}, {2 * factor, true}, {factor + 1, false}, {0, false}, {-factor, false}};
  } else {
    ADD_FAILURE() << "a constraint the probes cannot read: '" << constraint << "'";
  }
  std::vector<ConstraintProbe> probes;
  for (const auto& [value, admitted] : values) {
    std::string value_text =
        integer ? std::to_string(static_cast<int64_t>(value)) : util::option_text(static_cast<double>(value));
    probes.push_back({list ? "[" + value_text + "]" : value_text, admitted});
  }
  return probes;
}

// Probes every constrained key of `table`. `validate` is the struct's real check (its check(), or what the command
// that reads the table runs). A value just inside a bound may break one of the table's rules (e.g. a warm-up of
// pct_start · steps > 1): then only the key's own constraint is checked. Returns the number of keys probed.
template <typename Options>
int expect_constraints_enforced(const util::OptionTable<Options>& table,
                                const std::function<void(const Options&)>& validate, const Options& defaults = {}) {
  int probed = 0;
  for (const auto& row : table.rows()) {
    if (row.constraint.empty()) continue;
    ++probed;
    for (const ConstraintProbe& probe : constraint_probes(row.constraint, row.type)) {
      SCOPED_TRACE(row.key + " = " + probe.text + " (must be " + row.constraint + ")");
      io::Config config(table.yaml(defaults), "the table's defaults");
      config.apply_overrides({row.key + "=" + probe.text});
      Options options = defaults;
      try {
        for (const auto& each : table.rows()) each.read(config, each.key, options);
      } catch (const Error& error) {  // a value its field cannot hold (a negative unsigned)
        EXPECT_FALSE(probe.admitted) << error.what();
        EXPECT_NE(std::string(error.what()).find(row.key), std::string::npos) << error.what();
        continue;
      }
      EXPECT_EQ(row.holds(options), probe.admitted) << "the row's test disagrees with its text";
      if (!probe.admitted) {
        const std::string named = row.key + " must be " + row.constraint;
        try {
          table.check(options);
          ADD_FAILURE() << "the table accepted it";
        } catch (const Error& error) {
          EXPECT_NE(std::string(error.what()).find(named), std::string::npos) << error.what();
        }
        EXPECT_THROW(validate(options), Error) << "the struct's check accepted it";
        continue;
      }
      bool rules_hold = true;
      const typename util::OptionTable<Options>::KeyOf key = [](const std::string& k) { return k; };
      for (const auto& rule : table.rules()) rules_hold = rules_hold && rule(options, key).empty();
      if (!rules_hold) continue;
      try {
        table.check(options);
        validate(options);
      } catch (const Error& error) {
        ADD_FAILURE() << "refused a value its constraint admits: " << error.what();
      }
    }
  }
  return probed;
}

}  // namespace fslam::testing
