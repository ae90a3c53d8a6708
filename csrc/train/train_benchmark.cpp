#include "fslam/train/train_benchmark.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>

#include "fslam/data/tartanair_dataset.h"
#include "fslam/geom/se3.h"
#include "fslam/net/benchmark_support.h"
#include "fslam/net/convolution_flops.h"
#include "fslam/net/prior/prior_branch.h"
#include "fslam/net/stage_profiler.h"
#include "fslam/train/trainer.h"
#include "fslam/util/check.h"

namespace fslam::train {
namespace {

// The order of the stages in the table: the order in which a step runs them.
const std::vector<std::string>& stage_order() {
  static const std::vector<std::string> stages = {"adaptation encode",
                                                  "prior encode",
                                                  "descriptor fusion",
                                                  "prior context",
                                                  "context encode",
                                                  "correlation volume",
                                                  "correlation lookup",
                                                  "update operator",
                                                  "BA",
                                                  "reliability masks",
                                                  "losses",
                                                  "backward",
                                                  "optimiser",
                                                  "gradient all-reduce",
                                                  "other"};
  return stages;
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

// A camera moving sideways (0.05 per frame) with random inverse depths in [0.3, 1] and random images.
TrainBatch generated_batch(const TrainBenchOptions& o) {
  at::Generator gen = at::detail::createCPUGenerator(o.seed);
  TrainBatch batch;
  batch.images = at::randint(0, 256, {1, o.frames, 3, o.height, o.width}, gen, at::TensorOptions().dtype(at::kByte));
  at::Tensor xi = at::zeros({1, o.frames, 6});
  xi.select(2, 0).copy_(0.05 * at::arange(o.frames, at::kFloat));
  batch.poses = geom::se3::exp(xi);
  batch.disps = 0.3 + 0.7 * at::rand({1, o.frames, o.height, o.width}, gen);
  const double f = o.width / 2.0;
  batch.intrinsics = at::tensor({f, f, (o.width - 1) / 2.0, (o.height - 1) / 2.0}, at::kFloat).repeat({1, o.frames, 1});
  std::tie(batch.ii, batch.jj) = data::band_graph(o.frames, o.radius);
  return batch;
}

TrainBenchRow benchmark_precision(const TrainBenchOptions& o, const std::string& amp, const TrainBatch& host_batch,
                                  const c10::Device& device) {
  net::HybridFlowNetOptions net_options;
  net_options.prior = net::parse_prior_kind(o.prior);
  at::manual_seed(o.seed);
  net::HybridFlowNet model(net_options);
  if (model->prior_branch() != nullptr) net::randomize_weights(*model->prior_branch(), o.seed + 1);
  model->to(device);
  TrainerOptions trainer_options;
  trainer_options.iterations = o.iterations;
  trainer_options.restart_probability = 0.0;
  trainer_options.amp = parse_mixed_precision(amp);
  trainer_options.schedule.total_steps = 1000;  // the learning rate does not change the cost
  trainer_options.seed = o.seed;
  Trainer trainer(model, trainer_options);
  const TrainBatch batch = batch_on_device(host_batch, device);

  TrainBenchRow row;
  row.amp = amp;
  {
    const net::ConvolutionFlopCounter flops;
    trainer.train_step(batch);  // warm-up: allocator, oneDNN / cuDNN plans
    net::synchronize_device(device);
    row.convolution_gflop = (flops.forward_flops() + flops.backward_flops()) / 1e9;
  }
  std::vector<double> times, cpu_times;
  for (int64_t r = 0; r < o.repeats; ++r) {
    net::PeakMemory memory(device);
    memory.start();
    const double cpu_start = net::process_cpu_ms();
    const auto start = std::chrono::steady_clock::now();
    trainer.train_step(batch);
    net::synchronize_device(device);
    times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    cpu_times.push_back(net::process_cpu_ms() - cpu_start);
    const double mib = memory.stop_mib();
    row.peak_mib = (r == 0 || mib < 0) ? mib : std::max(row.peak_mib, mib);
  }
  row.step_ms = median(times);
  row.cpu_ms = median(cpu_times);

  std::map<std::string, std::vector<double>> stages;
  std::vector<double> profiled;
  for (int64_t r = 0; r < o.repeats; ++r) {
    const net::StageProfiler profiler(device);
    const auto start = std::chrono::steady_clock::now();
    trainer.train_step(batch);
    net::synchronize_device(device);
    const double total = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    profiled.push_back(total);
    std::map<std::string, double> stage_ms = profiler.stage_ms();
    double inside = 0;
    for (const auto& [name, ms] : stage_ms) inside += ms;
    stage_ms["other"] = std::max(0.0, total - inside);
    for (const std::string& name : stage_order()) stages[name].push_back(stage_ms.count(name) ? stage_ms[name] : 0.0);
    for (const auto& [name, ms] : stage_ms) {
      FSLAM_CHECK(std::find(stage_order().begin(), stage_order().end(), name) != stage_order().end(),
                  "train benchmark: stage '", name, "' is missing from the table's order");
    }
  }
  row.profiled_step_ms = median(profiled);
  for (const auto& [name, values] : stages) row.stage_ms[name] = median(values);
  std::fprintf(stderr, "  amp %-5s step %10.1f ms  CPU %10.1f ms  peak %10.1f MiB  convolutions %.1f GFLOP/s\n",
               amp.c_str(), row.step_ms, row.cpu_ms, row.peak_mib, row.convolution_gflop / (row.step_ms / 1e3));
  return row;
}

}  // namespace

void TrainBenchOptions::check() const {
  const bool prior_on = prior == "foundationstereo";
  FSLAM_CHECK(prior_on || prior == "none", "train benchmark: prior must be none or foundationstereo, got '", prior,
              "'");
  FSLAM_CHECK(height > 0 && width > 0 && height % 8 == 0 && width % 8 == 0,
              "train benchmark: height and width must be positive multiples of 8, got ", height, "x", width);
  FSLAM_CHECK(frames >= 2, "train benchmark: frames must be >= 2, got ", frames);
  FSLAM_CHECK(radius >= 1, "train benchmark: radius must be >= 1, got ", radius);
  FSLAM_CHECK(iterations >= 1, "train benchmark: iterations must be >= 1, got ", iterations);
  FSLAM_CHECK(repeats >= 1, "train benchmark: repeats must be >= 1, got ", repeats);
  FSLAM_CHECK(device == "cpu" || device == "cuda", "train benchmark: device must be cpu or cuda, got '", device, "'");
  if (device == "cuda") {
    FSLAM_CHECK(at::hasCUDA(), "train benchmark: device cuda asked for, but no CUDA device is present");
  }
  FSLAM_CHECK(!precisions.empty(), "train benchmark: precisions is empty");
  for (const std::string& amp : precisions) {
    const MixedPrecision parsed = parse_mixed_precision(amp);
    FSLAM_CHECK(parsed == MixedPrecision::kNone || device == "cuda", "train benchmark: precision ", amp,
                " needs device cuda (mixed precision is CUDA autocast)");
  }
}

TrainBenchResult run_train_benchmark(const TrainBenchOptions& options) {
  options.check();
  const c10::Device device = options.device == "cuda" ? c10::Device(c10::kCUDA, 0) : c10::Device(c10::kCPU);
  TrainBenchResult result;
  result.device_name = options.device;
  result.cpu = net::cpu_description();
  result.threads = at::get_num_threads();
  result.peak_gflops = net::measured_convolution_gflops(device);
  const TrainBatch batch = generated_batch(options);
  result.edges = batch.ii.size(0);
  for (const std::string& amp : options.precisions) {
    result.rows.push_back(benchmark_precision(options, amp, batch, device));
  }
  return result;
}

std::string train_benchmark_markdown(const TrainBenchResult& result, const TrainBenchOptions& options) {
  std::ostringstream out;
  out << "Device " << result.device_name << ", " << result.threads << " intra-op threads; one training step at "
      << options.height << "x" << options.width << ", " << options.frames << " frames, " << result.edges
      << " edges (|i - j| <= " << options.radius << "), " << options.iterations << " iterations, prior "
      << options.prior << ", no restart, AdamW; median of " << options.repeats
      << " after one warm-up; CPU: the process's user + system time (all threads); peak: "
      << (result.device_name == "cuda" ? "CUDA peak allocated bytes above those before the step"
                                       : "resident-set high-water mark above the resident set before the step")
      << ".\n\n";
  char peak[32];
  std::snprintf(peak, sizeof(peak), "%.1f", result.peak_gflops);
  out << "CPU: " << result.cpu << ". Convolutions: the step's forward and backward convolution arithmetic over its "
      << "wall time, against this device's own 3x3 convolution rate (128 -> 128 channels, 8 x 64x64, same threads): "
      << peak << " GFLOP/s.\n\n";
  out << "| amp | step [ms] | CPU [ms] | peak [MiB] | convolutions [GFLOP] | [GFLOP/s] | of the measured rate |\n"
      << "|---|---:|---:|---:|---:|---:|---:|\n";
  char line[256];
  for (const TrainBenchRow& r : result.rows) {
    const double rate = r.convolution_gflop / (r.step_ms / 1e3);
    std::snprintf(line, sizeof(line), "| %s | %.1f | %.1f | %s | %.2f | %.1f | %.0f %% |\n", r.amp.c_str(), r.step_ms,
                  r.cpu_ms, net::format_peak_mib(r.peak_mib).c_str(), r.convolution_gflop, rate,
                  100.0 * rate / result.peak_gflops);
    out << line;
  }
  out << "\nStages (observed steps";
  if (result.device_name == "cuda") out << ", the device awaited at every stage boundary";
  out << "):\n\n| stage |";
  for (const TrainBenchRow& r : result.rows) out << " amp " << r.amp << " [ms] | share |";
  out << "\n|---|";
  for (size_t k = 0; k < result.rows.size(); ++k) out << "---:|---:|";
  out << "\n";
  for (const std::string& stage : stage_order()) {
    bool present = false;
    for (const TrainBenchRow& r : result.rows) present = present || r.stage_ms.at(stage) > 0;
    if (!present) continue;
    out << "| " << stage << " |";
    for (const TrainBenchRow& r : result.rows) {
      std::snprintf(line, sizeof(line), " %.1f | %.1f %% |", r.stage_ms.at(stage),
                    100.0 * r.stage_ms.at(stage) / r.profiled_step_ms);
      out << line;
    }
    out << "\n";
  }
  out << "| step (observed) |";
  for (const TrainBenchRow& r : result.rows) {
    std::snprintf(line, sizeof(line), " %.1f | 100 %% |", r.profiled_step_ms);
    out << line;
  }
  out << "\n";
  return out.str();
}

}  // namespace fslam::train
