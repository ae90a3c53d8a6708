// Summary statistics of a list of errors, as evo reports them (numpy semantics: median averages the two middle
// values of an even count, std is the population standard deviation, ddof 0).
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace fslam::eval {

struct ErrorStatistics {
  std::size_t count = 0;
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0, sse = 0;

  // ("rmse", rmse), ("mean", ...), ("median"), ("std"), ("min"), ("max"), ("sse"): the order the CLI prints.
  std::vector<std::pair<std::string, double>> named() const;
};

// Throws fslam::Error on an empty list or a non-finite error.
ErrorStatistics compute_statistics(const std::vector<double>& errors);

}  // namespace fslam::eval
