// The training benchmark behind `fslam bench train`: time and peak memory of one full optimiser step
// (Trainer::train_step) at a given resolution, clip length, band graph and iteration count, and its split into
// stages (fslam/net/stage_profiler.h): adaptation encode, prior encode (FeatureNet), descriptor fusion, prior
// context (ContextNet) or context encode (prior none), correlation volume, correlation lookup, update operator,
// BA, reliability masks, losses, backward, optimiser, gradient all-reduce, and "other" (the step's time outside
// any stage).
//
// The clip is generated in memory (random images, a camera moving sideways, random inverse depths): the cost of a
// step does not depend on what the images show. Weights: the trainable network as initialised, the frozen prior
// random (N(0, 1/fan_in)). One run per step (no restarts), AdamW. Per precision (train.amp): one warm-up step, then
// `repeats` unobserved steps (median wall and CPU time, largest peak memory) and `repeats` observed ones (median
// time per stage; on CUDA the profiler waits for the device at every stage boundary). The step's convolution
// arithmetic (net::ConvolutionFlopCounter) over its wall time, next to the machine's own measured convolution rate,
// makes figures of different CPUs comparable.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace fslam::train {

struct TrainBenchOptions {
  int64_t height = 384, width = 512;       // multiples of 8 (of 64 with the prior)
  int64_t frames = 6;                      // clip length (≥ 2)
  int64_t radius = 2;                      // edges i ≠ j with |i − j| ≤ radius, both directions (18 for 6 frames)
  int64_t iterations = 15;                 // update iterations per step
  std::string prior = "foundationstereo";  // none | foundationstereo
  std::string device = "cpu";              // cpu | cuda
  std::vector<std::string> precisions = {"none"};  // train.amp values: none, bf16, fp16 (the reduced ones: cuda)
  int64_t repeats = 3;
  uint64_t seed = 0;
  void check() const;  // throws fslam::Error naming the field
};

struct TrainBenchRow {
  std::string amp;
  double step_ms = 0, cpu_ms = 0;          // median of the unobserved steps
  double peak_mib = 0;                     // negative: not measurable here
  std::map<std::string, double> stage_ms;  // median per stage of the observed steps, "other" included
  double profiled_step_ms = 0;             // median wall time of the observed steps
  double convolution_gflop = 0;            // forward + backward convolution arithmetic of one step (GFLOP)
};

struct TrainBenchResult {
  std::vector<TrainBenchRow> rows;
  std::string device_name;
  std::string cpu;         // net::cpu_description()
  double peak_gflops = 0;  // net::measured_convolution_gflops on the device, same threads
  int threads = 0;
  int64_t edges = 0;
};

TrainBenchResult run_train_benchmark(const TrainBenchOptions& options);
std::string train_benchmark_markdown(const TrainBenchResult& result, const TrainBenchOptions& options);

}  // namespace fslam::train
