// Where an option table (util/option_table.h) reads its values from: typed lookups by dotted key. io::Config
// implements it; the interface keeps the tables free of YAML so that core layers can hold theirs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fslam::util {

class OptionValues {
 public:
  virtual ~OptionValues() = default;
  // Each throws fslam::Error naming the key when it is missing or its value has another type.
  virtual bool get_bool(const std::string& dotted_key) const = 0;
  virtual int64_t get_int(const std::string& dotted_key) const = 0;
  virtual double get_double(const std::string& dotted_key) const = 0;
  virtual std::string get_string(const std::string& dotted_key) const = 0;
  virtual std::vector<double> get_doubles(const std::string& dotted_key) const = 0;
  virtual std::vector<int64_t> get_ints(const std::string& dotted_key) const = 0;
};

}  // namespace fslam::util
