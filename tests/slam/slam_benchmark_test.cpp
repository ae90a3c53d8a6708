// The SLAM driver's benchmark (fslam/slam/slam_benchmark.h) end to end on the CPU at small sizes: its counts follow
// the interval rule and its times add up. No timed assertions.
#include "fslam/slam/slam_benchmark.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "fslam/slam/classical_flow_source.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

TEST(SlamBenchmark, RunsTheDriverEndToEndWithCountsOfTheIntervalRuleAndTimesThatAddUp) {
  at::set_num_threads(1);
  SlamBenchOptions options;
  options.height = 64;
  options.width = 64;
  options.prior = false;
  options.frames = 16;
  options.warmup_frames = 4;
  options.keyframe_interval = 3;
  const SlamBenchResult r = run_slam_benchmark(options);
  EXPECT_EQ(r.frames, 16);
  EXPECT_EQ(r.keyframes_made, 1 + (16 - 1) / 3);
  EXPECT_EQ(r.keyframes + r.removed_keyframes, r.keyframes_made);
  EXPECT_GT(r.track_seconds, 0);
  EXPECT_GT(r.finish_seconds, 0);
  EXPECT_GT(r.fps(), 0);
  EXPECT_GE(r.tracking_fps(), r.fps());
  // 6 keyframes (fewer than SlamOptions::warmup): the initialisation runs in finish(), on the frontend's timer.
  double driver = 0;
  for (const char* stage : {"motion filter", "frontend", "backend", "filler"}) {
    EXPECT_GT(r.driver_seconds.at(stage), 0) << stage;
    driver += r.driver_seconds.at(stage);
  }
  EXPECT_LE(driver, r.total_seconds());
  double network = 0;
  for (const char* stage : {"adaptation encode", "context encode", "correlation lookup", "update operator", "BA"}) {
    ASSERT_TRUE(r.network_ms.count(stage)) << stage;
    EXPECT_GT(r.network_ms.at(stage), 0) << stage;
  }
  for (const auto& [stage, ms] : r.network_ms) {
    if (stage != "other") network += ms;
  }
  EXPECT_LE(network, 1000.0 * r.observed_seconds);
  EXPECT_EQ(r.network_calls.at("adaptation encode"), r.frames + (r.frames - r.keyframes_made))
      << "every frame once while tracking, and every non-keyframe again in the final filler";
  EXPECT_EQ(r.network_calls.at("context encode"), r.keyframes_made);
  const std::string table = slam_benchmark_markdown(r, options);
  for (const char* text : {"end-to-end FPS", "Driver stages", "Network stages", "Host syncs", "| 16 | 6 |"}) {
    EXPECT_NE(table.find(text), std::string::npos) << text << " missing in\n" << table;
  }
}

TEST(SlamBenchmark, RunsWithThePriorAtASmallSize) {
  at::set_num_threads(1);
  SlamBenchOptions options;
  options.height = 64;
  options.width = 64;
  options.frames = 3;
  options.warmup_frames = 0;
  options.keyframe_interval = 1;
  const SlamBenchResult r = run_slam_benchmark(options);
  EXPECT_EQ(r.frames, 3);
  EXPECT_EQ(r.keyframes_made, 3);
  ASSERT_TRUE(r.network_ms.count("prior encode"));
  EXPECT_EQ(r.network_calls.at("prior encode"), 3);
  EXPECT_EQ(r.network_calls.at("prior context"), 3);
}

TEST(SlamBenchmark, RunsACallersClassicalSourceWithItsTimesInsideTheRunAndNoNetwork) {
  at::set_num_threads(1);
  SlamBenchOptions options;
  options.height = 96;  // a multiple of 8 only: the network's size rule with the prior does not apply
  options.width = 128;
  options.frames = 12;
  options.warmup_frames = 0;
  options.keyframe_interval = 3;
  const SlamBenchResult r =
      run_slam_benchmark(options, [] { return std::make_shared<ClassicalFlowSource>(ClassicalFlowOptions{}); });
  EXPECT_EQ(r.flow_source, "classical");
  EXPECT_EQ(r.frames, 12);
  EXPECT_EQ(r.keyframes_made, 1 + (12 - 1) / 3);
  const auto classical = std::dynamic_pointer_cast<ClassicalFlowSource>(r.source);
  ASSERT_NE(classical, nullptr);
  const ClassicalFlowStats& stats = classical->stats();
  // The motion filter alone measures 11 distinct pairs (every frame after the first against its keyframe).
  EXPECT_GE(stats.pairs_computed, 11);
  EXPECT_GT(stats.edge_reuses, 0) << "update iterations after an edge's first reuse its target";
  EXPECT_GT(stats.pair_seconds, 0);
  EXPECT_GT(stats.ba_seconds, 0);
  EXPECT_LE(stats.pair_seconds + stats.ba_seconds, r.total_seconds());
  EXPECT_EQ(r.network_ms.count("adaptation encode"), 0u) << "no network runs";
  const std::string table = slam_benchmark_markdown(r, options);
  EXPECT_NE(table.find("classical flow source) at 96x128"), std::string::npos) << table;
  EXPECT_EQ(table.find("Network stages"), std::string::npos) << table;
}

TEST(SlamBenchmark, BadOptionsAreRejectedNamingTheOption) {
  auto message = [](const SlamBenchOptions& o) {
    try {
      o.check();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  SlamBenchOptions o;
  o.height = 100;
  EXPECT_NE(message(o).find("multiples of 64 with the prior"), std::string::npos) << message(o);
  o = SlamBenchOptions{};
  o.prior_dtype = "bf16";
  EXPECT_NE(message(o).find("prior dtype bf16 needs a CUDA device"), std::string::npos) << message(o);
  o = SlamBenchOptions{};
  o.network_dtype = "float8";
  EXPECT_NE(message(o).find("network dtype must be fp32, bf16 or fp16"), std::string::npos) << message(o);
  o = SlamBenchOptions{};
  o.device = "cuda:x";
  EXPECT_NE(message(o).find("device must be cpu, cuda or cuda:N"), std::string::npos) << message(o);
  o = SlamBenchOptions{};
  o.keyframe_interval = 0;
  EXPECT_NE(message(o).find("keyframe interval"), std::string::npos) << message(o);
}

}  // namespace
}  // namespace fslam::slam
