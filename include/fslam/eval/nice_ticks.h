// Axis ticks at round numbers: a step of 1, 2 or 5 × 10^k, as plotting libraries choose them (Heckbert, "Nice
// numbers for graph labels", Graphics Gems 1990), so that labels read -1.5, -1.0, -0.5 instead of -1.68, -0.836.
#pragma once

#include <string>
#include <vector>

namespace fslam::eval {

struct AxisTicks {
  double step = 0;             // 1, 2 or 5 × 10^k
  std::vector<double> values;  // the multiples of `step` inside [lo, hi], ascending
  int decimals = 0;            // decimals that show every value of the step exactly
};

// The smallest nice step that puts at most `max_ticks` ticks into [lo, hi] (lo < hi, both finite, max_ticks >= 2).
AxisTicks nice_ticks(double lo, double hi, int max_ticks = 6);

// `value` with the ticks' decimals; never "-0".
std::string format_tick(const AxisTicks& ticks, double value);

}  // namespace fslam::eval
