#include "fslam/eval/nice_ticks.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

// The range of the TUM plot that printed ticks -1.68, -0.836, 0.0101: steps of 0.5 and labels with one decimal.
TEST(NiceTicks, RoundStepsOfOneTwoOrFiveTimesAPowerOfTen) {
  const AxisTicks ticks = nice_ticks(-1.68, 0.0101);
  EXPECT_DOUBLE_EQ(ticks.step, 0.5);
  ASSERT_EQ(ticks.values.size(), 4u);
  EXPECT_EQ(format_tick(ticks, ticks.values[0]), "-1.5");
  EXPECT_EQ(format_tick(ticks, ticks.values[3]), "0.0");
  EXPECT_EQ(nice_ticks(0, 10).step, 2.0);    // 10 / 5 intervals = 2
  EXPECT_EQ(nice_ticks(0, 10.5).step, 5.0);  // > 2 per interval: the next nice step
  EXPECT_EQ(nice_ticks(0, 1e-3).step, 2e-4);
  EXPECT_EQ(nice_ticks(0, 1e-3).decimals, 4);
  EXPECT_EQ(nice_ticks(-300, 700).values.front(), -200.0);
  EXPECT_EQ(format_tick(nice_ticks(-300, 700), 600), "600");
  // Every tick a whole multiple of the step, inside the range, at most max_ticks of them.
  for (const auto& [lo, hi] : {std::pair{-0.836, 3.17}, std::pair{12.3, 12.31}, std::pair{-7e4, -6.5e4}}) {
    const AxisTicks t = nice_ticks(lo, hi);
    const double mantissa = t.step / std::pow(10.0, std::floor(std::log10(t.step)));
    EXPECT_TRUE(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 || std::abs(mantissa - 5) < 1e-9);
    ASSERT_GE(t.values.size(), 2u);
    EXPECT_LE(t.values.size(), 6u);
    for (const double v : t.values) {
      EXPECT_GE(v, lo - 1e-9 * t.step);
      EXPECT_LE(v, hi + 1e-9 * t.step);
      EXPECT_NEAR(v / t.step, std::round(v / t.step), 1e-9);
    }
  }
  EXPECT_EQ(format_tick(nice_ticks(-1, 1), -1e-17), "0.0");  // never "-0.0"
  EXPECT_THROW(nice_ticks(1, 1), Error);
  EXPECT_THROW(nice_ticks(0, 1, 1), Error);
}

}  // namespace
}  // namespace fslam::eval
