#include "fslam/eval/statistics.h"

#include <algorithm>
#include <cmath>

#include "fslam/util/check.h"

namespace fslam::eval {

std::vector<std::pair<std::string, double>> ErrorStatistics::named() const {
  return {{"rmse", rmse}, {"mean", mean}, {"median", median}, {"std", std}, {"min", min}, {"max", max}, {"sse", sse}};
}

ErrorStatistics compute_statistics(const std::vector<double>& errors) {
  FSLAM_CHECK(!errors.empty(), "compute_statistics: no errors (no associated poses)");
  ErrorStatistics s;
  s.count = errors.size();
  const double n = static_cast<double>(errors.size());
  double sum = 0, sse = 0;
  for (double e : errors) {
    FSLAM_CHECK(std::isfinite(e), "compute_statistics: non-finite error");
    sum += e;
    sse += e * e;
  }
  s.mean = sum / n;
  s.sse = sse;
  s.rmse = std::sqrt(sse / n);
  double var = 0;
  for (double e : errors) var += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(var / n);
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.max = sorted.back();
  const std::size_t mid = sorted.size() / 2;
  s.median = sorted.size() % 2 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  return s;
}

}  // namespace fslam::eval
