#include "fslam/eval/nice_ticks.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "fslam/util/check.h"

namespace fslam::eval {

AxisTicks nice_ticks(double lo, double hi, int max_ticks) {
  FSLAM_CHECK(std::isfinite(lo) && std::isfinite(hi) && lo < hi, "nice_ticks: bad range [", lo, ", ", hi, "]");
  FSLAM_CHECK(max_ticks >= 2, "nice_ticks: max_ticks ", max_ticks, " is below 2");
  // A step of at least span / (max_ticks − 1) puts at most max_ticks multiples into the range.
  const double min_step = (hi - lo) / (max_ticks - 1);
  const int exponent = static_cast<int>(std::floor(std::log10(min_step)));
  AxisTicks ticks;
  for (int e = exponent; ticks.step == 0; ++e) {
    for (const int mantissa : {1, 2, 5}) {
      const double step = mantissa * std::pow(10.0, e);
      if (step >= min_step * (1 - 1e-12)) {
        ticks.step = step;
        ticks.decimals = std::max(0, -e);
        break;
      }
    }
  }
  const double first = std::ceil(lo / ticks.step - 1e-9), last = std::floor(hi / ticks.step + 1e-9);
  for (double k = first; k <= last; ++k) ticks.values.push_back(k * ticks.step);
  return ticks;
}

std::string format_tick(const AxisTicks& ticks, double value) {
  // Values within a thousandth of a step of zero are zero (k · step rounds to -0.000 otherwise).
  if (std::abs(value) < 1e-3 * ticks.step) value = 0;
  std::ostringstream out;
  out << std::fixed << std::setprecision(ticks.decimals) << value;
  return out.str();
}

}  // namespace fslam::eval
