// What the benchmarks share (`fslam bench net`, `fslam bench train`): the measures of a call — wall time after the
// device has finished, the process's CPU time (user + system, all threads: on a shared machine the steadier measure
// of the work), peak memory above what was held before the call — and seeded random weights.
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>
#include <torch/nn/module.h>

#include <cstdint>
#include <functional>
#include <string>

namespace fslam::net {

// Waits for the device's queued work (a no-op on the CPU).
void synchronize_device(const c10::Device& device);

// User + system CPU time of the process so far, all threads, in ms.
double process_cpu_ms();

// Peak memory of the work between start() and stop_mib(). CPU: the resident-set high-water mark (VmHWM, reset
// through /proc/self/clear_refs) above the resident set at start(), after returning freed heap pages to the system
// (malloc_trim), so it includes what BLAS/oneDNN allocate. CUDA: the caching allocator's peak allocated bytes above
// those allocated at start().
class PeakMemory {
 public:
  explicit PeakMemory(const c10::Device& device) : device_(device) {}
  void start();
  double stop_mib() const;  // negative: not measurable here (no /proc/self/clear_refs)

 private:
  c10::Device device_;
  int64_t baseline_ = 0;
  bool measurable_ = true;
};

struct Sample {
  double ms = 0, cpu_ms = 0, peak_mib = 0;
};

// The CPU as a benchmark table names it: /proc/cpuinfo's model name and its widest vector extension
// ("AMD EPYC, AVX2"; "AVX-512" when avx512f is present), or "unknown CPU".
std::string cpu_description();

// A peak for the Markdown tables: "%.1f" MiB, or "n/a" when not measurable (negative).
std::string format_peak_mib(double peak_mib);

// One warm-up call, then `repeats` timed calls: the median wall and CPU times and the largest peak.
Sample measure(const std::function<void()>& call, const c10::Device& device, int64_t repeats);

// Conv/linear weights N(0, 1/fan_in) from `seed`; 1-D parameters keep their constructor values (unit norm weights,
// zero biases): activations stay of order one, which keeps denormals and overflow out of the timings. Used where a
// benchmark needs trained-looking weights it does not have (the frozen prior).
void randomize_weights(torch::nn::Module& module, uint64_t seed);

}  // namespace fslam::net
