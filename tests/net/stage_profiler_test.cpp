// The stage profiler: exclusive times of nested fslam:: user scopes, nothing of other scopes or other threads.
#include "fslam/net/stage_profiler.h"

#include <ATen/record_function.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "fslam/util/check.h"

namespace fslam::net {
namespace {

using Clock = std::chrono::steady_clock;

void sleep_ms(int ms) {
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
}

TEST(StageProfiler, ChargesNestedStagesExclusivelyAndIgnoresOtherScopesAndThreads) {
  const StageProfiler profiler{c10::Device(c10::kCPU)};
  const auto start = Clock::now();
  {
    RECORD_USER_SCOPE("fslam::outer");
    sleep_ms(2);
    {
      RECORD_USER_SCOPE("fslam::inner");
      sleep_ms(50);
    }
    {
      RECORD_USER_SCOPE("somebody else's scope");  // charged to the enclosing stage
      sleep_ms(2);
    }
  }
  const double total = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  std::thread([] { RECORD_USER_SCOPE("fslam::another thread"); }).join();

  const std::map<std::string, double> stages = profiler.stage_ms();
  ASSERT_EQ(stages.size(), 2u);
  ASSERT_TRUE(stages.count("outer") && stages.count("inner"));
  EXPECT_GE(stages.at("inner"), 50.0);
  EXPECT_GE(stages.at("outer"), 4.0);
  // Exclusive: the stages lie inside the measured interval without overlapping (an inclusive outer stage would
  // count the 50 ms twice).
  EXPECT_LE(stages.at("outer") + stages.at("inner"), total);
  EXPECT_EQ(profiler.stage_calls(), (std::map<std::string, int64_t>{{"inner", 1}, {"outer", 1}}));
}

TEST(StageProfiler, ResetsAndAllowsOneProfilerPerThread) {
  StageProfiler profiler{c10::Device(c10::kCPU)};
  { RECORD_USER_SCOPE("fslam::stage"); }
  EXPECT_EQ(profiler.stage_ms().size(), 1u);
  EXPECT_THROW(StageProfiler{c10::Device(c10::kCPU)}, fslam::Error);
  { RECORD_USER_SCOPE("fslam::stage"); }
  EXPECT_EQ(profiler.stage_calls().at("stage"), 2);
  profiler.reset();
  EXPECT_TRUE(profiler.stage_ms().empty());
  EXPECT_TRUE(profiler.stage_calls().empty());
}

}  // namespace
}  // namespace fslam::net
