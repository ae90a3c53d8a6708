#include "fslam/corr/corr_benchmark.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <c10/core/CPUAllocator.h>
#include <torch/csrc/autograd/autograd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>

#include "corr_dispatch.h"
#include "fslam/corr/alt_corr_block.h"
#include "fslam/corr/corr_block.h"
#include "fslam/corr/corr_lookup.h"
#include "fslam/corr/corr_reference.h"
#include "fslam/device/cuda_device.h"
#include "fslam/util/check.h"

#if defined(FSLAM_CORR_WITH_CUDA)
#include <c10/cuda/CUDACachingAllocator.h>
#include <c10/cuda/CUDAFunctions.h>
#endif

namespace fslam::corr {
namespace {

// Counts the bytes of live CPU allocations made through it (wrapping c10's allocator). Never destroyed: tensors
// allocated through it may outlive the benchmark.
class CountingCpuAllocator final : public c10::Allocator {
 public:
  explicit CountingCpuAllocator(c10::Allocator* base) : base_(base) {}

  c10::DataPtr allocate(size_t bytes) override {
    auto* block = new Block{base_->allocate(bytes), bytes, this};
    const int64_t now = current_.fetch_add(static_cast<int64_t>(bytes)) + static_cast<int64_t>(bytes);
    int64_t peak = peak_.load();
    while (now > peak && !peak_.compare_exchange_weak(peak, now)) {
    }
    return c10::DataPtr(block->inner.get(), block, &release, c10::Device(c10::kCPU));
  }
  void copy_data(void* dest, const void* src, std::size_t count) const override { default_copy_data(dest, src, count); }

  void reset_peak() { peak_.store(current_.load()); }
  int64_t current() const { return current_.load(); }
  int64_t peak() const { return peak_.load(); }
  c10::Allocator* base() const { return base_; }

 private:
  struct Block {
    c10::DataPtr inner;
    size_t bytes;
    CountingCpuAllocator* owner;
  };
  static void release(void* context) {
    auto* block = static_cast<Block*>(context);
    block->owner->current_.fetch_sub(static_cast<int64_t>(block->bytes));
    delete block;
  }

  c10::Allocator* base_;
  std::atomic<int64_t> current_{0}, peak_{0};
};

CountingCpuAllocator& counting_allocator() {
  static auto* allocator = new CountingCpuAllocator(c10::GetCPUAllocator());
  return *allocator;
}

// Installs the counting allocator while alive.
class CpuCountingScope {
 public:
  CpuCountingScope() { c10::SetCPUAllocator(&counting_allocator(), kPriority); }
  ~CpuCountingScope() { c10::SetCPUAllocator(counting_allocator().base(), kPriority); }

 private:
  static constexpr uint8_t kPriority = 100;
};

struct Sample {
  double ms;
  double peak_mib;
};

void synchronize(const at::Device& device) {
#if defined(FSLAM_CORR_WITH_CUDA)
  if (device.is_cuda()) c10::cuda::device_synchronize();
#endif
}

#if defined(FSLAM_CORR_WITH_CUDA)
// The allocator's statistics take an explicit index (−1 throws): the index-less "cuda" is the current device.
c10::DeviceIndex statistics_index(const at::Device& cuda_device) {
  return *device::cuda_statistics_device(cuda_device, c10::cuda::current_device());
}
#endif

void reset_peak(const at::Device& device, int64_t* baseline) {
#if defined(FSLAM_CORR_WITH_CUDA)
  if (device.is_cuda()) {
    c10::cuda::CUDACachingAllocator::resetPeakStats(statistics_index(device));
    *baseline = c10::cuda::CUDACachingAllocator::getDeviceStats(statistics_index(device)).allocated_bytes[0].current;
    return;
  }
#endif
  counting_allocator().reset_peak();
  *baseline = counting_allocator().current();
}

int64_t peak_bytes(const at::Device& device, int64_t baseline) {
#if defined(FSLAM_CORR_WITH_CUDA)
  if (device.is_cuda()) {
    return c10::cuda::CUDACachingAllocator::getDeviceStats(statistics_index(device)).allocated_bytes[0].peak - baseline;
  }
#endif
  return counting_allocator().peak() - baseline;
}

Sample measure(const std::function<void()>& call, const at::Device& device, int64_t repeats) {
  call();  // warm-up
  synchronize(device);
  std::vector<double> times;
  int64_t peak = 0;
  for (int64_t r = 0; r < repeats; ++r) {
    int64_t baseline = 0;
    reset_peak(device, &baseline);
    const auto start = std::chrono::steady_clock::now();
    call();
    synchronize(device);
    const auto stop = std::chrono::steady_clock::now();
    times.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
    peak = std::max(peak, peak_bytes(device, baseline));
  }
  std::sort(times.begin(), times.end());
  return {times[times.size() / 2], static_cast<double>(peak) / (1024.0 * 1024.0)};
}

// The first `count` ordered pairs (i != j) of the fewest frames that have that many, nearest pairs first.
std::pair<int64_t, std::vector<std::pair<int64_t, int64_t>>> make_edges(int64_t count) {
  int64_t frames = 2;
  while (frames * (frames - 1) < count) ++frames;
  std::vector<std::pair<int64_t, int64_t>> edges;
  for (int64_t d = 1; d < frames && static_cast<int64_t>(edges.size()) < count; ++d) {
    for (int64_t i = 0; i < frames && static_cast<int64_t>(edges.size()) < count; ++i) {
      if (i + d < frames) edges.emplace_back(i, i + d);
      if (i - d >= 0 && static_cast<int64_t>(edges.size()) < count) edges.emplace_back(i, i - d);
    }
  }
  return {frames, edges};
}

at::ScalarType parse_dtype(const std::string& name) {
  if (name == "float32") return at::kFloat;
  if (name == "float16") return at::kHalf;
  if (name == "bfloat16") return at::kBFloat16;
  throw Error("corr benchmark: dtype must be float32, float16 or bfloat16, got '" + name + "'");
}

at::Tensor sum_all(const at::Tensor& t) {
  return t.to(at::kFloat).sum();
}

void backward_to(const at::Tensor& out, const std::vector<at::Tensor>& inputs) {
  torch::autograd::grad({sum_all(out)}, inputs, {}, /*retain_graph=*/false, /*create_graph=*/false,
                        /*allow_unused=*/true);
}

}  // namespace

void CorrBenchOptions::check() const {
  FSLAM_CHECK(!edges.empty(), "corr benchmark: edges is empty");
  for (const int64_t e : edges) FSLAM_CHECK(e >= 1, "corr benchmark: edge count must be >= 1, got ", e);
  FSLAM_CHECK(height >= 16 && width >= 16, "corr benchmark: height and width must be >= 16 (4 levels of >= 2 px), got ",
              height, "x", width);
  FSLAM_CHECK(channels >= 1, "corr benchmark: channels must be >= 1, got ", channels);
  FSLAM_CHECK(scope == "all" || scope == "lookup" || scope == "full",
              "corr benchmark: scope must be all, lookup or full, got '", scope, "'");
  FSLAM_CHECK(repeats >= 1, "corr benchmark: repeats must be >= 1, got ", repeats);
  FSLAM_CHECK(device == "cpu" || device == "cuda", "corr benchmark: device must be cpu or cuda, got '", device, "'");
  const at::ScalarType type = parse_dtype(dtype);
  FSLAM_CHECK(device == "cuda" || type == at::kFloat, "corr benchmark: ", dtype, " needs device cuda");
  if (device == "cuda") {
    FSLAM_CHECK(detail::cuda_kernels_compiled(), "corr benchmark: this build has no CUDA kernels");
    FSLAM_CHECK(at::hasCUDA(), "corr benchmark: device cuda asked for, but no CUDA device is present");
  }
}

CorrBenchResult run_corr_benchmark(const CorrBenchOptions& options) {
  options.check();
  const at::Device device = options.device == "cuda" ? at::Device(at::kCUDA, 0) : at::Device(at::kCPU);
  const at::ScalarType dtype = parse_dtype(options.dtype);
  const auto opts = at::TensorOptions().dtype(dtype).device(device);
  const CorrOptions corr_options;  // radius 3, 4 levels, DROID scale
  CorrBenchResult result;
  result.device_name = options.device;
  result.threads = at::get_num_threads();
  std::unique_ptr<CpuCountingScope> counting;
  if (!device.is_cuda()) counting = std::make_unique<CpuCountingScope>();

  for (const int64_t E : options.edges) {
    const auto [N, pairs] = make_edges(E);
    std::vector<int64_t> ii_v, jj_v;
    for (const auto& [i, j] : pairs) {
      ii_v.push_back(i);
      jj_v.push_back(j);
    }
    const at::Tensor ii = at::tensor(ii_v, at::kLong).to(device), jj = at::tensor(jj_v, at::kLong).to(device);
    const int64_t h = options.height, w = options.width, C = options.channels;
    at::Generator gen = at::detail::createCPUGenerator(options.seed + static_cast<uint64_t>(E));
    const at::Tensor fmaps = at::randn({1, N, C, h, w}, gen, at::kFloat).to(opts);
    const at::Tensor ys = at::arange(h, at::kFloat).view({h, 1}).expand({h, w});
    const at::Tensor xs = at::arange(w, at::kFloat).view({1, w}).expand({h, w});
    const at::Tensor grid = at::stack({xs, ys}, -1).view({1, 1, h, w, 2});
    const at::Tensor coords = (grid + 2.0 * at::randn({1, E, h, w, 2}, gen, at::kFloat)).to(device);
    const at::Tensor coords_ref = coords.to(dtype);  // grid_sample wants the input's dtype

    auto add = [&](const std::string& method, const std::string& scope, const std::string& pass, Sample s) {
      result.rows.push_back({method, scope, pass, E, s.ms, s.peak_mib});
      std::fprintf(stderr, "  %-16s %-6s %-7s E=%-3lld %10.1f ms %10.1f MiB\n", method.c_str(), scope.c_str(),
                   pass.c_str(), static_cast<long long>(E), s.ms, s.peak_mib);
    };

    // Pyramid stored once for the lookup-only rows (not counted in their peak).
    std::vector<at::Tensor> pyramid;
    {
      const at::NoGradGuard no_grad;
      const CorrBlock block(fmaps, ii, jj, corr_options);
      pyramid = block.pyramid();
    }
    double volume_bytes = 0;
    for (const at::Tensor& level : pyramid) volume_bytes += static_cast<double>(level.nbytes());
    result.volume_mib.emplace_back(E, volume_bytes / (1024.0 * 1024.0));
    std::vector<at::Tensor> leaves;
    for (const at::Tensor& level : pyramid) leaves.push_back(level.detach().set_requires_grad(true));
    const at::Tensor coords_leaf = coords.detach().set_requires_grad(true);
    const at::Tensor coords_ref_leaf = coords_ref.detach().set_requires_grad(true);
    const at::Tensor flat = coords_leaf.reshape({E, h, w, 2}), flat_ref = coords_ref_leaf.reshape({E, h, w, 2});

    // Composite: grid_sample per level, concatenated; kernel: corr_lookup_pyramid (all levels into one output).
    auto lookup = [&](bool composite) {
      if (!composite) return corr_lookup_pyramid(leaves, flat, corr_options.radius);
      std::vector<at::Tensor> out;
      for (int64_t l = 0; l < corr_options.levels; ++l) {
        const double s = 1.0 / static_cast<double>(int64_t{1} << l);
        out.push_back(reference_lookup(leaves[l], flat_ref * s, corr_options.radius));
      }
      return at::cat(out, 1);
    };
    std::vector<at::Tensor> lookup_inputs = leaves;
    for (const bool bwd : {false, true}) {
      if (options.scope == "full") break;
      const std::string pass = bwd ? "fwd+bwd" : "fwd";
      for (const bool composite : {true, false}) {
        if (composite && !options.composite) continue;
        std::vector<at::Tensor> inputs = leaves;
        inputs.push_back(composite ? coords_ref_leaf : coords_leaf);
        add(composite ? "composite" : "kernel", "lookup", pass,
            measure(
                [&] {
                  const at::Tensor out = bwd ? lookup(composite) : [&] {
                    const at::NoGradGuard no_grad;
                    return lookup(composite);
                  }();
                  if (bwd) backward_to(out, inputs);
                },
                device, options.repeats));
      }
    }
    pyramid.clear();
    leaves.clear();

    // The whole layer from the feature maps.
    const at::Tensor fmaps_leaf = fmaps.detach().set_requires_grad(true);
    for (const bool bwd : {false, true}) {
      if (options.scope == "lookup") break;
      const std::string pass = bwd ? "fwd+bwd" : "fwd";
      auto run = [&](const std::function<at::Tensor()>& forward, const at::Tensor& coords_input) {
        return [&, forward, coords_input] {
          if (!bwd) {
            const at::NoGradGuard no_grad;
            forward();
            return;
          }
          backward_to(forward(), {fmaps_leaf, coords_input});
        };
      };
      if (options.composite) {
        add("composite", "full", pass,
            measure(run([&] { return reference_correlation(fmaps_leaf, ii, jj, coords_ref_leaf, corr_options); },
                        coords_ref_leaf),
                    device, options.repeats));
      }
      add("kernel", "full", pass,
          measure(run([&] { return CorrBlock(fmaps_leaf, ii, jj, corr_options)(coords_leaf); }, coords_leaf), device,
                  options.repeats));
      add("memory-efficient", "full", pass,
          measure(run([&] { return AltCorrBlock(fmaps_leaf, corr_options)(coords_leaf, ii, jj); }, coords_leaf), device,
                  options.repeats));
    }
  }
  return result;
}

std::string corr_benchmark_markdown(const CorrBenchResult& result, const CorrBenchOptions& options) {
  std::ostringstream out;
  char line[256];
  out << "Device " << result.device_name << ", " << result.threads << " intra-op threads, " << options.height << "x"
      << options.width << ", C = " << options.channels << ", " << options.dtype << ", radius 3, 4 levels, median of "
      << options.repeats << " after one warm-up.\n\n";
  out << "| method | scope | pass | edges | time [ms] | peak [MiB] |\n|---|---|---|---:|---:|---:|\n";
  for (const CorrBenchRow& r : result.rows) {
    std::snprintf(line, sizeof(line), "| %s | %s | %s | %lld | %.1f | %.1f |\n", r.method.c_str(), r.scope.c_str(),
                  r.pass.c_str(), static_cast<long long>(r.edges), r.ms, r.peak_mib);
    out << line;
  }
  auto find = [&](const std::string& method, const std::string& scope, const std::string& pass,
                  int64_t edges) -> const CorrBenchRow* {
    for (const CorrBenchRow& r : result.rows) {
      if (r.method == method && r.scope == scope && r.pass == pass && r.edges == edges) return &r;
    }
    return nullptr;
  };
  out << "\n";
  for (const auto& [edges, volume_mib] : result.volume_mib) {
    for (const std::string pass : {"fwd", "fwd+bwd"}) {
      const CorrBenchRow* composite = find("composite", "lookup", pass, edges);
      const CorrBenchRow* kernel = find("kernel", "lookup", pass, edges);
      if (composite != nullptr && kernel != nullptr) {
        std::snprintf(line, sizeof(line), "- %lld edges, %s: kernel lookup %.2fx faster than the composite lookup\n",
                      static_cast<long long>(edges), pass.c_str(), composite->ms / kernel->ms);
        out << line;
      }
      const CorrBenchRow* alt = find("memory-efficient", "full", pass, edges);
      const CorrBenchRow* stored = find("kernel", "full", pass, edges);
      if (alt != nullptr) {
        std::snprintf(line, sizeof(line),
                      "- %lld edges, %s: memory-efficient peak %.1f MiB = %.3f of the stored pyramid (%.1f MiB)%s\n",
                      static_cast<long long>(edges), pass.c_str(), alt->peak_mib, alt->peak_mib / volume_mib,
                      volume_mib,
                      stored != nullptr ? (", " + std::to_string(alt->peak_mib / stored->peak_mib).substr(0, 5) +
                                           " of the kernel variant's peak")
                                              .c_str()
                                        : "");
        out << line;
      }
    }
  }
  return out.str();
}

}  // namespace fslam::corr
