#include "fslam/slam/slam_benchmark.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <ATen/detail/CUDAHooksInterface.h>
#include <c10/core/DeviceGuard.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <vector>

#include "fslam/data/frame.h"
#include "fslam/net/benchmark_support.h"
#include "fslam/net/hybrid_flow_net.h"
#include "fslam/net/stage_profiler.h"
#include "fslam/slam/host_sync.h"
#include "fslam/slam/network_flow_source.h"
#include "fslam/slam/slam_system.h"
#include "fslam/util/check.h"

#if defined(FSLAM_SLAM_WITH_CUDA)
#include <c10/cuda/CUDAFunctions.h>
#include <c10/util/Exception.h>
#endif

namespace fslam::slam {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The generated scene: a textured plane at world z = kPlaneDepth (metres), the texture spanning
// [−kTextureExtent, kTextureExtent]² and mirrored beyond; the camera starts at the origin looking down +z.
constexpr double kPlaneDepth = 2.0, kTextureExtent = 2.0;
constexpr int64_t kTextureSize = 1024;
// Camera motion per frame: sideways (about 5 px of flow per frame at 384×512, so that the interval rule's keyframes
// are a few grid pixels apart, as the motion filter's threshold would space them), slowly forwards, and a yaw swing.
constexpr double kSidewaysStep = 0.025, kForwardStep = 0.002, kYawAmplitude = 0.1, kYawPeriod = 100.0;

// Noise at several scales (cells per side), up-sampled bilinearly: structure at every level of the correlation
// pyramid. [1, 3, kTextureSize, kTextureSize] float in [0, 255].
at::Tensor generated_texture(at::Generator& gen) {
  at::Tensor texture = at::zeros({1, 3, kTextureSize, kTextureSize});
  double weight = 1.0;
  for (const int64_t cells : {8, 32, 128, 512}) {
    const at::Tensor noise = at::rand({1, 3, cells, cells}, gen);
    texture += weight * at::upsample_bilinear2d(noise, {kTextureSize, kTextureSize}, /*align_corners=*/false);
    weight *= 0.7;
  }
  const at::Tensor low = texture.amin(), high = texture.amax();
  return (texture - low) / (high - low) * 255.0;
}

// Frame t of the camera path rendered by intersecting every pixel's ray with the plane.
data::Frame render_frame(const at::Tensor& texture, int64_t t, int64_t height, int64_t width) {
  const double fx = 0.8 * width, fy = fx, cx = (width - 1) / 2.0, cy = (height - 1) / 2.0;
  const double yaw = kYawAmplitude * std::sin(2.0 * M_PI * t / kYawPeriod);
  const double centre_x = kSidewaysStep * t, centre_z = kForwardStep * t;
  const at::Tensor v = at::arange(height, at::kFloat).view({height, 1}).expand({height, width});
  const at::Tensor u = at::arange(width, at::kFloat).view({1, width}).expand({height, width});
  const at::Tensor ray_x = (u - cx) / fx, ray_y = (v - cy) / fy;
  // World ray: the camera ray rotated by the yaw about the vertical (y) axis.
  const at::Tensor world_x = std::cos(yaw) * ray_x + std::sin(yaw);
  const at::Tensor world_z = -std::sin(yaw) * ray_x + std::cos(yaw);
  const at::Tensor s = (kPlaneDepth - centre_z) / world_z;
  const at::Tensor grid = at::stack({(centre_x + s * world_x) / kTextureExtent, (s * ray_y) / kTextureExtent}, -1);
  const at::Tensor image = at::grid_sampler_2d(texture, grid.unsqueeze(0), /*interpolation_mode=*/0,
                                               /*padding_mode=*/2, /*align_corners=*/false);
  data::Frame frame;
  frame.index = t;
  frame.source_index = t;
  frame.timestamp = t / 30.0;
  frame.image = image[0].round().clamp(0, 255).to(at::kByte).contiguous();
  frame.intrinsics = at::tensor({fx, fy, cx, cy}, at::kDouble);
  return frame;
}

std::vector<data::Frame> generated_sequence(const SlamBenchOptions& o, int64_t count) {
  at::Generator gen = at::detail::createCPUGenerator(o.seed);
  const at::Tensor texture = generated_texture(gen);
  std::vector<data::Frame> frames;
  frames.reserve(count);
  for (int64_t t = 0; t < count; ++t) frames.push_back(render_frame(texture, t, o.height, o.width));
  return frames;
}

// The motion filter at a fixed keyframe rate: the wrapped source's motion() runs for every frame (its cost is the
// benchmark's), and its value (arbitrary with random weights) is replaced so that every interval-th tracked frame
// reaches any threshold. Everything else is forwarded.
class IntervalKeyframes final : public FlowSource {
 public:
  IntervalKeyframes(std::shared_ptr<FlowSource> source, int64_t interval)
      : source_(std::move(source)), interval_(interval) {}

  FrameEncoding encode(const data::Frame& frame, const at::Tensor& grid_intrinsics) override {
    return source_->encode(frame, grid_intrinsics);
  }
  void encode_keyframe(const data::Frame& frame, FrameEncoding& encoding) override {
    ++keyframes_made_;
    since_keyframe_ = 0;
    source_->encode_keyframe(frame, encoding);
  }
  double motion(const FrameEncoding& keyframe, const FrameEncoding& frame, const at::Tensor& grid_intrinsics) override {
    source_->motion(keyframe, frame, grid_intrinsics);
    return ++since_keyframe_ >= interval_ ? std::numeric_limits<double>::infinity() : 0.0;
  }
  void update(GraphUpdate& update) override { source_->update(update); }
  std::string name() const override { return source_->name(); }
  c10::Device device() const override { return source_->device(); }

  int64_t keyframes_made() const { return keyframes_made_; }

 private:
  std::shared_ptr<FlowSource> source_;
  int64_t interval_;
  int64_t since_keyframe_ = 0;
  int64_t keyframes_made_ = 0;
};

#if defined(FSLAM_SLAM_WITH_CUDA)
// While alive, counts every CUDA synchronisation of the calling thread: LibTorch's sync debug mode warns at each
// one (a device→host copy, .item(), a blocking host→device copy, a stream or device synchronisation), and this
// handler counts the warnings instead of printing them.
class CudaSyncCounter final : public c10::WarningHandler {
 public:
  CudaSyncCounter() : previous_(c10::cuda::warning_state().get_sync_debug_mode()), guard_(this) {
    c10::cuda::warning_state().set_sync_debug_mode(c10::cuda::SyncDebugMode::L_WARN);
  }
  ~CudaSyncCounter() override { c10::cuda::warning_state().set_sync_debug_mode(previous_); }
  CudaSyncCounter(const CudaSyncCounter&) = delete;
  CudaSyncCounter& operator=(const CudaSyncCounter&) = delete;

  void process(const c10::Warning& warning) override {
    if (warning.msg().find("synchronizing CUDA operation") != std::string::npos) ++count_;
  }
  int64_t count() const { return count_; }

 private:
  c10::cuda::SyncDebugMode previous_;
  c10::WarningUtils::WarningHandlerGuard guard_;
  int64_t count_ = 0;
};
#endif

void add_sample(SyncCount& count, int64_t syncs) {
  ++count.frames;
  count.total += syncs;
  count.max = std::max(count.max, syncs);
}

struct DriverRun {
  base::RunStats stats;
  double track_seconds = 0, finish_seconds = 0;
  int64_t keyframes_made = 0;
  SyncProfile syncs;
  std::shared_ptr<FlowSource> source;  // the run's source (without the interval rule)
};

// One run of the driver over the first `count` frames, then finish(); `syncs` counts synchronisations so far
// (host_syncs, or a CUDA counter).
DriverRun run_driver(const std::vector<data::Frame>& frames, int64_t count, const SlamBenchOptions& o,
                     const BenchFlowSourceFactory& make_source, const c10::Device& device,
                     const std::function<int64_t()>& syncs_so_far = host_syncs) {
  DriverRun run;
  run.source = make_source();
  auto source = std::make_shared<IntervalKeyframes>(run.source, o.keyframe_interval);
  SlamOptions options;
  options.filler.mode = FillerMode::kFinal;  // DROID-SLAM's, and what run_slam picks for a sequence
  options.buffer = std::max<int64_t>(options.warmup, 1 + (count - 1) / o.keyframe_interval) + 1;
  SlamSystem system(options, source, o.height, o.width);
  const Clock::time_point start = Clock::now();
  for (int64_t f = 0; f < count; ++f) {
    const int64_t syncs = syncs_so_far(), made = source->keyframes_made();
    const bool was_initialized = system.initialized();
    FSLAM_CHECK(system.track(frames[f]), "slam benchmark: the driver stopped at frame ", f, ": ", system.message());
    const int64_t used = syncs_so_far() - syncs;
    if (source->keyframes_made() == made) {
      add_sample(run.syncs.non_keyframe, used);
    } else if (was_initialized) {
      add_sample(run.syncs.keyframe_frontend, used);
    } else {
      add_sample(system.initialized() ? run.syncs.keyframe_init : run.syncs.keyframe_before_init, used);
    }
  }
  net::synchronize_device(device);
  run.track_seconds = seconds_since(start);
  const Clock::time_point finish_start = Clock::now();
  const int64_t syncs = syncs_so_far();
  const SlamResult result = system.finish([&frames](int64_t index) { return frames.at(index); });
  run.syncs.finish = syncs_so_far() - syncs;
  net::synchronize_device(device);
  run.finish_seconds = seconds_since(finish_start);
  run.stats = result.stats;
  run.keyframes_made = source->keyframes_made();
  return run;
}

// `option` names the option in the error.
at::ScalarType parse_dtype(const std::string& option, const std::string& name) {
  if (name == "fp32" || name == "float32") return at::kFloat;
  if (name == "bf16" || name == "bfloat16") return at::kBFloat16;
  if (name == "fp16" || name == "float16") return at::kHalf;
  throw Error("slam benchmark: " + option + " must be fp32, bf16 or fp16 (or float32, bfloat16, float16), got '" +
              name + "'");
}

bool valid_device_name(const std::string& name) {
  if (name == "cpu" || name == "cuda") return true;
  const std::string prefix = "cuda:";
  return name.size() > prefix.size() && name.compare(0, prefix.size(), prefix) == 0 &&
         std::all_of(name.begin() + prefix.size(), name.end(), [](char c) { return c >= '0' && c <= '9'; });
}

void append_network_stages(std::ostringstream& out, const SlamBenchResult& r) {
  char line[512];
  out << "\nNetwork stages (exclusive";
  if (r.device_name.rfind("cuda", 0) == 0) out << "; a second run, the device awaited at every stage boundary";
  std::snprintf(line, sizeof(line), "; observed run %.2f s):\n\n", r.observed_seconds);
  out << line << "| stage | calls | ms | ms per frame | share |\n|---|---:|---:|---:|---:|\n";
  std::vector<std::pair<std::string, double>> stages(r.network_ms.begin(), r.network_ms.end());
  std::stable_sort(stages.begin(), stages.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  for (const auto& [stage, ms] : stages) {
    const auto calls = r.network_calls.find(stage);
    const std::string count = calls != r.network_calls.end() ? std::to_string(calls->second) : "-";
    std::snprintf(line, sizeof(line), "| %s | %s | %.1f | %.2f | %.1f %% |\n", stage.c_str(), count.c_str(), ms,
                  ms / r.frames, 100.0 * ms / (1000.0 * r.observed_seconds));
    out << line;
  }
}

void append_host_syncs(std::ostringstream& out, const SlamBenchResult& r) {
  char line[512];
  out << "\nHost syncs: the counted device→host reads, the driver's and the core's (host_sync.h)";
  if (r.cuda_syncs_counted) out << ", and every CUDA synchronisation (LibTorch's sync debug mode)";
  out << ", per tracked frame (docs/slam_gpu.md):\n\n| tracked frame | frames | counted mean | counted max |";
  if (r.cuda_syncs_counted) out << " CUDA mean | CUDA max |";
  out << "\n|---|---:|---:|---:|" << (r.cuda_syncs_counted ? "---:|---:|" : "") << "\n";
  using Kind = SyncCount SyncProfile::*;
  const std::pair<const char*, Kind> kinds[] = {
      {"not a keyframe", &SyncProfile::non_keyframe},
      {"keyframe before the initialisation", &SyncProfile::keyframe_before_init},
      {"keyframe that initialises", &SyncProfile::keyframe_init},
      {"keyframe with the frontend", &SyncProfile::keyframe_frontend}};
  for (const auto& [kind, member] : kinds) {
    const SyncCount& driver = r.host_syncs.*member;
    std::snprintf(line, sizeof(line), "| %s | %lld | %.2f | %lld |", kind, static_cast<long long>(driver.frames),
                  driver.mean(), static_cast<long long>(driver.max));
    out << line;
    if (r.cuda_syncs_counted) {
      const SyncCount& cuda = r.cuda_syncs.*member;
      std::snprintf(line, sizeof(line), " %.1f | %lld |", cuda.mean(), static_cast<long long>(cuda.max));
      out << line;
    }
    out << "\n";
  }
  const auto per_frame = [&r](int64_t total) { return r.frames > 0 ? static_cast<double>(total) / r.frames : 0.0; };
  std::snprintf(line, sizeof(line), "\nCounted: finish() %lld, the whole run %lld (%.2f per frame).",
                static_cast<long long>(r.host_syncs.finish), static_cast<long long>(r.host_syncs.total()),
                per_frame(r.host_syncs.total()));
  out << line;
  if (r.cuda_syncs_counted) {
    std::snprintf(line, sizeof(line), " CUDA: finish() %lld, the whole run %lld (%.1f per frame).",
                  static_cast<long long>(r.cuda_syncs.finish), static_cast<long long>(r.cuda_syncs.total()),
                  per_frame(r.cuda_syncs.total()));
    out << line;
  }
  out << "\n";
}

}  // namespace

void SlamBenchOptions::check() const {
  FSLAM_CHECK(valid_device_name(device), "slam benchmark: device must be cpu, cuda or cuda:N, got '", device, "'");
  const c10::Device parsed(device);
  if (parsed.is_cuda()) {
    FSLAM_CHECK(at::hasCUDA(), "slam benchmark: device ", device, " asked for, but no CUDA device is present");
    const int count = at::detail::getCUDAHooks().getNumGPUs();
    FSLAM_CHECK(!parsed.has_index() || parsed.index() < count, "slam benchmark: device ", device, " asked for, but ",
                count, " CUDA devices are present");
  }
  const int64_t multiple = prior ? 64 : 8;
  FSLAM_CHECK(height > 0 && width > 0 && height % multiple == 0 && width % multiple == 0,
              "slam benchmark: height and width must be positive multiples of ", multiple,
              prior ? " with the prior" : " without the prior", ", got ", height, "x", width);
  FSLAM_CHECK(frames >= 2, "slam benchmark: frames must be >= 2, got ", frames);
  FSLAM_CHECK(warmup_frames == 0 || warmup_frames >= 2, "slam benchmark: warmup frames must be 0 or >= 2, got ",
              warmup_frames);
  FSLAM_CHECK(keyframe_interval >= 1, "slam benchmark: keyframe interval must be >= 1, got ", keyframe_interval);
  for (const auto& [option, name] :
       {std::pair<std::string, std::string>{"prior dtype", prior_dtype}, {"network dtype", network_dtype}}) {
    const at::ScalarType dtype = parse_dtype(option, name);
    FSLAM_CHECK(dtype == at::kFloat || parsed.is_cuda(), "slam benchmark: ", option, " ", name,
                " needs a CUDA device (reduced precision is CUDA autocast); on the CPU use float32");
  }
}

SlamBenchResult run_slam_benchmark(const SlamBenchOptions& options, const BenchFlowSourceFactory& make_source) {
  SlamBenchOptions o = options;
  if (make_source) o.prior = false;  // no network: its size rule (multiples of 64 with the prior) does not apply
  o.check();
  const c10::Device device(o.device);
  // cuda:N: kernels that take the current device's stream run on N too.
  const c10::DeviceGuard device_guard(device);
  SlamBenchResult result;
  result.device_name = device.str();
  result.threads = at::get_num_threads();
  const std::vector<data::Frame> frames = generated_sequence(o, std::max(o.frames, o.warmup_frames));

  BenchFlowSourceFactory source = make_source;
  if (!source) {
    net::HybridFlowNetOptions net_options;
    net_options.prior = o.prior ? net::PriorKind::kFoundationStereo : net::PriorKind::kNone;
    at::manual_seed(o.seed);
    net::HybridFlowNet model(net_options);
    if (model->prior_branch() != nullptr) net::randomize_weights(*model->prior_branch(), o.seed + 1);
    model->to(device);
    if (model->prior_branch() != nullptr) {
      model->prior_branch()->set_inference_dtype(parse_dtype("prior dtype", o.prior_dtype));
    }
    model->set_autocast_dtype(parse_dtype("network dtype", o.network_dtype));
    source = [model, half_features = o.half_features] {
      return std::make_shared<NetworkFlowSource>(model, half_features);
    };
  }

  if (o.warmup_frames > 0) {
    std::fprintf(stderr, "slam benchmark: warm-up over %lld frames\n", static_cast<long long>(o.warmup_frames));
    run_driver(frames, o.warmup_frames, o, source, device);
  }
  // On the CPU the profiler costs nothing measurable, so one observed run gives the FPS and the stages; on CUDA it
  // waits for the device at every stage boundary, so the FPS comes from a run it does not observe.
  std::map<std::string, double> network_ms;
  std::map<std::string, int64_t> network_calls;
  DriverRun timed, observed;
  {
    net::PeakMemory memory(device);
    memory.start();
    std::fprintf(stderr, "slam benchmark: timed run over %lld frames\n", static_cast<long long>(o.frames));
    if (device.is_cuda()) {
      timed = run_driver(frames, o.frames, o, source, device);
    } else {
      const net::StageProfiler profiler(device);
      timed = run_driver(frames, o.frames, o, source, device);
      network_ms = profiler.stage_ms();
      network_calls = profiler.stage_calls();
    }
    result.peak_mib = memory.stop_mib();
  }
  observed = timed;
  if (device.is_cuda()) {
    std::fprintf(stderr, "slam benchmark: observed run over %lld frames\n", static_cast<long long>(o.frames));
    const net::StageProfiler profiler(device);
    observed = run_driver(frames, o.frames, o, source, device);
    network_ms = profiler.stage_ms();
    network_calls = profiler.stage_calls();
  }

  result.flow_source = timed.source->name();
  result.source = timed.source;
  result.frames = timed.stats.frames;
  result.keyframes_made = timed.keyframes_made;
  result.keyframes = timed.stats.keyframes;
  result.removed_keyframes = timed.stats.removed_keyframes;
  result.track_seconds = timed.track_seconds;
  result.finish_seconds = timed.finish_seconds;
  result.driver_seconds = {{"motion filter", timed.stats.times.motion_filter},
                           {"frontend", timed.stats.times.frontend},
                           {"backend", timed.stats.times.backend},
                           {"filler", timed.stats.times.filler}};
  result.observed_seconds = observed.track_seconds + observed.finish_seconds;
  double inside = 0;
  for (const auto& [name, ms] : network_ms) inside += ms;
  network_ms["other"] = std::max(0.0, 1000.0 * result.observed_seconds - inside);
  result.network_ms = network_ms;
  result.network_calls = network_calls;
  result.host_syncs = timed.syncs;
  result.stats_host_syncs = timed.stats.host_syncs;
#if defined(FSLAM_SLAM_WITH_CUDA)
  if (device.is_cuda() && o.count_cuda_syncs) {
    std::fprintf(stderr, "slam benchmark: run counting CUDA synchronisations over %lld frames\n",
                 static_cast<long long>(o.frames));
    const CudaSyncCounter counter;
    result.cuda_syncs = run_driver(frames, o.frames, o, source, device, [&counter] { return counter.count(); }).syncs;
    result.cuda_syncs_counted = true;
  }
#endif
  return result;
}

std::string slam_benchmark_markdown(const SlamBenchResult& r, const SlamBenchOptions& o) {
  std::ostringstream out;
  char line[512];
  const bool network = r.flow_source == "network";
  out << "Device " << r.device_name << ", " << r.threads << " intra-op threads; the SLAM driver (SlamSystem, "
      << r.flow_source << " flow source";
  if (network) {
    out << ", random weights, prior " << (o.prior ? "foundationstereo" : "none");
    if (o.prior) out << " in " << o.prior_dtype;
    out << ", update convolutions in " << o.network_dtype;
  }
  out << ") at " << o.height << "x" << o.width << " (grid " << o.height / 8 << "x" << o.width / 8
      << ") on a generated sequence; a keyframe every " << o.keyframe_interval << " frames; " << o.frames
      << " frames after a " << o.warmup_frames
      << "-frame warm-up run; finish() = global BA passes + final filler; peak: "
      << (r.device_name.rfind("cuda", 0) == 0 ? "CUDA peak allocated bytes above those before the run"
                                              : "resident-set high-water mark above the resident set before the run")
      << ".\n\n";
  out << "| frames | keyframes made | kept | removed | track [s] | finish [s] | total [s] | tracking FPS | "
         "end-to-end FPS | peak [MiB] |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::snprintf(line, sizeof(line), "| %lld | %lld | %lld | %lld | %.2f | %.2f | %.2f | %.2f | %.2f | %s |\n",
                static_cast<long long>(r.frames), static_cast<long long>(r.keyframes_made),
                static_cast<long long>(r.keyframes), static_cast<long long>(r.removed_keyframes), r.track_seconds,
                r.finish_seconds, r.total_seconds(), r.tracking_fps(), r.fps(),
                net::format_peak_mib(r.peak_mib).c_str());
  out << line;

  out << "\nDriver stages (SlamSystem's timers, the same run):\n\n| stage | s | ms per frame | share |\n"
         "|---|---:|---:|---:|\n";
  for (const char* stage : {"motion filter", "frontend", "backend", "filler"}) {
    const double s = r.driver_seconds.at(stage);
    std::snprintf(line, sizeof(line), "| %s | %.3f | %.1f | %.1f %% |\n", stage, s, 1000.0 * s / r.frames,
                  100.0 * s / r.total_seconds());
    out << line;
  }

  if (network) append_network_stages(out, r);
  append_host_syncs(out, r);
  return out.str();
}

}  // namespace fslam::slam
