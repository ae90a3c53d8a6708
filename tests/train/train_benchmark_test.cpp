// `fslam bench train` on a tiny clip: every stage of the step is timed, the stages add up to the observed step,
// and the options are checked.
#include "fslam/train/train_benchmark.h"

#include <gtest/gtest.h>

#include "fslam/util/check.h"

namespace fslam::train {
namespace {

TEST(TrainBenchmark, TimesEveryStageOfAStep) {
  TrainBenchOptions options;
  options.height = 64;
  options.width = 64;
  options.frames = 3;
  options.iterations = 2;
  options.prior = "none";
  options.repeats = 1;
  const TrainBenchResult result = run_train_benchmark(options);
  ASSERT_EQ(result.rows.size(), 1u);
  EXPECT_EQ(result.edges, 6);
  const TrainBenchRow& row = result.rows[0];
  EXPECT_GT(row.step_ms, 0);
  for (const char* stage : {"adaptation encode", "context encode", "correlation volume", "correlation lookup",
                            "update operator", "BA", "reliability masks", "losses", "backward", "optimiser"}) {
    ASSERT_TRUE(row.stage_ms.count(stage)) << stage;
    EXPECT_GT(row.stage_ms.at(stage), 0) << stage;
  }
  EXPECT_EQ(row.stage_ms.at("prior encode"), 0) << "prior none has no prior encode";
  double sum = 0;
  for (const auto& [name, ms] : row.stage_ms) sum += ms;
  EXPECT_NEAR(sum, row.profiled_step_ms, 1e-6 * row.profiled_step_ms + 1e-9);
  // The update operator alone runs the 3x3 convolutions of the GRU at 8x8 on 6 edges per iteration: a lower bound.
  EXPECT_GT(row.convolution_gflop, 2 * 2.0 * 6 * 8 * 8 * 128 * (128 + 128 + 128 + 64) * 9 * 3 / 1e9);
  EXPECT_GT(result.peak_gflops, 0);
  EXPECT_FALSE(result.cpu.empty());
  const std::string table = train_benchmark_markdown(result, options);
  EXPECT_NE(table.find("| update operator |"), std::string::npos) << table;
  EXPECT_NE(table.find("GFLOP/s"), std::string::npos) << table;
}

TEST(TrainBenchmark, RejectsBadOptions) {
  TrainBenchOptions options;
  options.height = 100;  // the grid needs multiples of 8 (the prior pads other multiples of 8)
  EXPECT_THROW(options.check(), fslam::Error);
  options.height = 96;
  EXPECT_NO_THROW(options.check());
  options = TrainBenchOptions{};
  options.precisions = {"bf16"};  // CUDA only
  EXPECT_THROW(options.check(), fslam::Error);
  options = TrainBenchOptions{};
  options.prior = "dinov3";
  EXPECT_THROW(options.check(), fslam::Error);
}

}  // namespace
}  // namespace fslam::train
