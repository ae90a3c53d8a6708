// Benchmark of the correlation layer (used by `fslam bench corr` and the core-only program fslam_corr_bench):
// time and peak memory of the composite reference (matmul + avg_pool2d + grid_sample), the kernel (CorrBlock:
// stored volume + our lookup kernel) and the memory-efficient variant (AltCorrBlock), forward and forward+backward,
// on deterministic random inputs (seeded).
//
// Peak memory: on CPU, bytes held by tensors allocated during the measured call (a counting wrapper around c10's
// CPU allocator, installed for the duration of the benchmark; buffers that BLAS or oneDNN allocate themselves are
// not seen); on CUDA, the caching allocator's peak allocated bytes above the bytes allocated before the call.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fslam::corr {

struct CorrBenchOptions {
  std::vector<int64_t> edges = {18, 48};  // edge counts to run (frames: the fewest with that many ordered pairs)
  int64_t height = 48, width = 64, channels = 128;
  int64_t repeats = 3;            // timed repetitions after one warm-up; the median is reported
  std::string device = "cpu";     // "cpu" or "cuda"
  std::string dtype = "float32";  // float32, float16, bfloat16 (the last two: CUDA only)
  bool composite = true;          // include the composite reference (slow and memory-hungry at 48 edges)
  std::string scope = "all";      // "lookup" (pyramid given), "full" (from the feature maps) or "all"
  uint64_t seed = 0;

  void check() const;  // throws fslam::Error naming the field
};

struct CorrBenchRow {
  std::string method;  // "composite", "kernel", "memory-efficient"
  std::string scope;   // "lookup" (pyramid given) or "full" (volume or pyramid built + lookup)
  std::string pass;    // "fwd" or "fwd+bwd"
  int64_t edges = 0;
  double ms = 0;        // median wall time of one call
  double peak_mib = 0;  // peak memory of one call, MiB
};

struct CorrBenchResult {
  std::vector<CorrBenchRow> rows;
  std::vector<std::pair<int64_t, double>> volume_mib;  // (edges, MiB of the stored pyramid)
  std::string device_name;
  int threads = 0;
};

CorrBenchResult run_corr_benchmark(const CorrBenchOptions& options);

// Markdown: one table of all rows, then the target ratios (kernel vs composite lookup time; memory-efficient peak
// vs the stored pyramid).
std::string corr_benchmark_markdown(const CorrBenchResult& result, const CorrBenchOptions& options);

}  // namespace fslam::corr
