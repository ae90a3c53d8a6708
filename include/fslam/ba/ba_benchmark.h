// The BA benchmark behind `fslam bench ba`: time per Gauss–Newton step of both implementations on SLAM-like
// graphs (each keyframe linked both ways to its 3 predecessors, plus a long-range edge pair to keyframe k − 8 for
// every fourth keyframe), on a synthetic consistent scene (a tilted plane seen by a sideways-moving camera), on the
// CPU or a CUDA device.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fslam::ba {

struct BaBenchOptions {
  std::vector<int64_t> keyframes{8, 16, 32, 64, 128};  // graph sizes
  int64_t height = 24;                                 // SLAM grid (the paper's is 48×64)
  int64_t width = 32;
  int64_t repeats = 3;   // timed steps per configuration (median reported), after one warm-up step
  bool geometry = true;  // with the geometry residual (Bi-Consistent BA)
  // Fraction of the pixels whose flow carries weight, drawn per (edge, pixel); the rest get ω = 0, as a classical
  // flow's texture gate and checks leave them (17 % weighted on fslam synth seed 43's pixel-edges). In (0, 1].
  double weighted_fraction = 1.0;
  std::vector<std::string> implementations{"torch", "fused"};
  std::string device = "cpu";  // "cpu" | "cuda" (the fused implementation's CUDA kernels, or ATen ops on the GPU)
  uint64_t seed = 0;
  void check() const;
};

struct BaBenchRow {
  int64_t keyframes = 0;
  int64_t edges = 0;
  std::string implementation;
  double ms_per_step = 0.0;  // median wall time of one bundle_adjust step (linearise, assemble, solve, update)
};

std::vector<BaBenchRow> run_ba_benchmark(const BaBenchOptions& options);
// Markdown table, one row per graph size, a column per implementation and the torch/fused ratio.
std::string ba_benchmark_markdown(const std::vector<BaBenchRow>& rows, const BaBenchOptions& options);

}  // namespace fslam::ba
