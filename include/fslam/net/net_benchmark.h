// The network benchmark behind `fslam bench net` and the core-only program fslam_net_bench: time and peak memory
// of the Hybrid Flow Network's parts at a SLAM working resolution (384×512: the prior at 192×256, the grid 48×64).
//
// Parts (each on deterministic inputs; weights random or default-initialised, which does not change the cost):
//   FeatureNet, ContextNet  the frozen prior on one image at half resolution, forward (no grad); in float32 and, on
//                           CUDA, in each requested reduced dtype (PriorBranch::set_inference_dtype: autocast);
//                           ContextNet computes its 1/4 heads, as PriorBranch::forward does;
//   adaptation              the trainable adaptation branch on one image at full resolution: forward (no grad)
//                           and forward + backward (gradients of all its weights);
//   step                    one HybridFlowNet::step on a `frames`-frame band graph (|i − j| ≤ 2, both directions:
//                           18 edges for 6 frames): forward without gradients on a given correlation volume (SLAM),
//                           and forward + backward with the volume built from the descriptors inside the call and
//                           gradients to the descriptors, the context and the network's weights (training);
//   encode+step             a full training iteration: encode() of every frame (prior: foundationstereo; its
//                           reduced dtype on CUDA), the correlation volume, one step, backward.
//
// CPU time (user + system of the whole process, all threads) is reported beside the wall time: on a shared machine
// it is the steadier measure of the work. Peak memory: on CPU the process's resident-set high-water mark (VmHWM, reset
// through /proc/self/clear_refs) above its resident set before the call, after returning freed heap pages to the system
// (malloc_trim), so it includes what BLAS/oneDNN allocate; on CUDA the caching allocator's peak allocated bytes above
// those allocated before the call.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fslam::net {

struct NetBenchOptions {
  int64_t height = 384, width = 512;  // working resolution, multiples of 64
  int64_t frames = 6;                 // frames of the band graph (>= 3)
  int64_t repeats = 3;                // timed calls after one warm-up; the median time is reported
  std::string device = "cpu";         // "cpu" or "cuda"
  // Prior dtypes: float32, float16, bfloat16 (the reduced ones need device cuda; they apply to FeatureNet,
  // ContextNet and encode+step).
  std::vector<std::string> dtypes = {"float32"};
  std::vector<std::string> parts = {"FeatureNet", "ContextNet", "adaptation", "step", "encode+step"};
  uint64_t seed = 0;

  void check() const;  // throws fslam::Error naming the field
};

struct NetBenchRow {
  std::string part;
  std::string pass;     // "fwd" or "fwd+bwd"
  std::string dtype;    // the prior's inference dtype (float32 for the trainable parts)
  std::string input;    // e.g. "1×3×192×256" or "6 frames, 18 edges"
  double ms = 0;        // median wall time of one call
  double cpu_ms = 0;    // median process CPU time (user + system, all threads) of one call
  double peak_mib = 0;  // negative: not measurable here
};

struct NetBenchResult {
  std::vector<NetBenchRow> rows;
  std::string device_name;
  int threads = 0;
  int64_t edges = 0;
};

NetBenchResult run_net_benchmark(const NetBenchOptions& options);
std::string net_benchmark_markdown(const NetBenchResult& result, const NetBenchOptions& options);

}  // namespace fslam::net
