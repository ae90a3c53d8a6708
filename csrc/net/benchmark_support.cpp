#include "fslam/net/benchmark_support.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <malloc.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "fslam/device/cuda_device.h"

#if defined(FSLAM_NET_WITH_CUDA)
#include <c10/cuda/CUDACachingAllocator.h>
#include <c10/cuda/CUDAFunctions.h>
#endif

namespace fslam::net {
namespace {

// A "<field>: <n> kB" line of /proc/self/status in bytes; -1 when absent.
int64_t status_bytes(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stoll(line.substr(field.size() + 1)) * 1024;
  }
  return -1;
}

#if defined(FSLAM_NET_WITH_CUDA)
// The allocator's statistics take an explicit index (−1 throws): the index-less "cuda" is the current device.
c10::DeviceIndex statistics_index(const c10::Device& cuda_device) {
  return *device::cuda_statistics_device(cuda_device, c10::cuda::current_device());
}
#endif

}  // namespace

void synchronize_device(const c10::Device& device) {
#if defined(FSLAM_NET_WITH_CUDA)
  if (device.is_cuda()) c10::cuda::device_synchronize();
#else
  (void)device;
#endif
}

double process_cpu_ms() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto ms = [](const timeval& t) { return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_usec) / 1e3; };
  return ms(usage.ru_utime) + ms(usage.ru_stime);
}

void PeakMemory::start() {
#if defined(FSLAM_NET_WITH_CUDA)
  if (device_.is_cuda()) {
    c10::cuda::device_synchronize();
    c10::cuda::CUDACachingAllocator::resetPeakStats(statistics_index(device_));
    baseline_ = c10::cuda::CUDACachingAllocator::getDeviceStats(statistics_index(device_)).allocated_bytes[0].current;
    return;
  }
#endif
  malloc_trim(0);  // freed heap pages back to the system, so that the resident set is what is held
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";  // resets VmHWM to the current resident set
  clear.close();
  measurable_ = !clear.fail();
  baseline_ = status_bytes("VmRSS");
}

double PeakMemory::stop_mib() const {
#if defined(FSLAM_NET_WITH_CUDA)
  if (device_.is_cuda()) {
    const auto stats = c10::cuda::CUDACachingAllocator::getDeviceStats(statistics_index(device_));
    return static_cast<double>(stats.allocated_bytes[0].peak - baseline_) / (1024.0 * 1024.0);
  }
#endif
  const int64_t peak = status_bytes("VmHWM");
  if (!measurable_ || peak < 0 || baseline_ < 0) return -1.0;
  return static_cast<double>(peak - baseline_) / (1024.0 * 1024.0);
}

std::string cpu_description() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line, model, flags;
  while (std::getline(cpuinfo, line) && (model.empty() || flags.empty())) {
    auto value = [&line] {
      const size_t colon = line.find(':');
      return colon == std::string::npos ? std::string() : line.substr(line.find_first_not_of(' ', colon + 1));
    };
    if (model.empty() && line.rfind("model name", 0) == 0) model = value();
    if (flags.empty() && line.rfind("flags", 0) == 0) flags = " " + value() + " ";
  }
  if (model.empty()) return "unknown CPU";
  const char* vector = flags.find(" avx512f ") != std::string::npos ? "AVX-512"
                       : flags.find(" avx2 ") != std::string::npos  ? "AVX2"
                                                                    : "no AVX2";
  return model + ", " + vector;
}

std::string format_peak_mib(double peak_mib) {
  if (peak_mib < 0) return "n/a";
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", peak_mib);
  return text;
}

Sample measure(const std::function<void()>& call, const c10::Device& device, int64_t repeats) {
  call();  // warm-up
  synchronize_device(device);
  std::vector<double> times, cpu_times;
  double peak = 0;
  for (int64_t r = 0; r < repeats; ++r) {
    PeakMemory memory(device);
    memory.start();
    const double cpu_start = process_cpu_ms();
    const auto start = std::chrono::steady_clock::now();
    call();
    synchronize_device(device);
    const auto stop = std::chrono::steady_clock::now();
    times.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
    cpu_times.push_back(process_cpu_ms() - cpu_start);
    const double mib = memory.stop_mib();
    peak = (r == 0 || mib < 0) ? mib : std::max(peak, mib);
  }
  std::sort(times.begin(), times.end());
  std::sort(cpu_times.begin(), cpu_times.end());
  return {times[times.size() / 2], cpu_times[cpu_times.size() / 2], peak};
}

void randomize_weights(torch::nn::Module& module, uint64_t seed) {
  at::NoGradGuard no_grad;
  at::Generator gen = at::detail::createCPUGenerator(seed);
  for (at::Tensor& p : module.parameters()) {
    if (p.dim() < 2) continue;
    const double fan_in = static_cast<double>(p.numel() / p.size(0));
    p.copy_(at::randn(p.sizes(), gen, at::TensorOptions().dtype(at::kFloat)) / std::sqrt(fan_in));
  }
}

}  // namespace fslam::net
