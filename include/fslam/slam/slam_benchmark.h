// The SLAM driver's benchmark behind `fslam bench slam` and the core-only program fslam_slam_bench: the whole
// online system (SlamSystem with the network flow source, or a source the caller makes: `fslam bench slam
// --flow-source classical`) over a sequence generated in memory, end to end.
//
// Sequence: a camera moving sideways and forwards with a gentle yaw in front of a textured plane, rendered with
// LibTorch ops (no image files, no OpenCV; deterministic in `seed`). Network: HybridFlowNet with random weights
// (the trainable parts as initialised, the frozen FoundationStereo-shaped prior N(0, 1/fan_in)); the cost does not
// depend on the weights, but the motion filter's decision does, so the benchmark fixes the keyframe rate: the
// source's motion-filter measurement runs for every frame (its cost is counted) and its value is replaced so that
// every `keyframe_interval`-th frame becomes a keyframe (for a caller's source too, so that sources compare at one
// rate). Everything else is the driver as `fslam slam` runs it with the default SlamOptions: initialisation after 8
// keyframes, frontend, keyframe removal, and in finish() the global BA passes and the final trajectory filler (each
// non-keyframe read again from memory).
//
// Protocol: one warm-up run over the first `warmup_frames` frames (allocator, oneDNN / cuDNN plans, every stage
// once), then the timed run over `frames` frames and finish(). Per-stage times come from the driver's own stage
// timers (base/run_stats.h) and from the network's stages (net::StageProfiler, exclusive). On CUDA the profiler waits
// for the device at every stage boundary, so there the stages come from a second, observed run and the FPS from the
// unobserved one; on the CPU one observed run gives both. Host syncs: the counted device→host reads, the driver's
// and the core's (host_sync.h, device/host_read.h), per tracked frame, by kind of frame, and in finish(); on CUDA also
// every synchronisation LibTorch makes (its sync debug mode, counted in a third, unobserved run).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

namespace fslam::slam {

class FlowSource;

// Makes the flow source of one driver run (each run gets a fresh one). The benchmark library is core-only
// (LibTorch), so sources with other dependencies (the classical one: OpenCV) come from the caller.
using BenchFlowSourceFactory = std::function<std::shared_ptr<FlowSource>()>;

struct SlamBenchOptions {
  std::string device = "cpu";         // cpu | cuda | cuda:N
  int64_t height = 384, width = 512;  // multiples of 64 with the prior, of 8 without
  int64_t frames = 120;               // frames of the timed run (≥ 2)
  int64_t warmup_frames = 16;         // frames of the untimed warm-up run (0: none)
  // Every K-th frame becomes a keyframe (≥ 1). 4: DROID-SLAM's demo thresholds made one keyframe every 3.75 frames
  // on the project's 384×512 synthetic demo sequence (docs/slam.md: 40 made, 23 of them removed, over 150 frames);
  // a made keyframe costs its frontend updates whether it is removed afterwards or not.
  int64_t keyframe_interval = 4;
  bool prior = true;  // the network's FoundationStereo-shaped prior (random weights), else prior none
  // The prior's inference dtype and the trainable convolutions' autocast dtype: float32 | bfloat16 | float16 (also
  // fp32 | bf16 | fp16); the reduced ones need a CUDA device.
  std::string prior_dtype = "float32";
  std::string network_dtype = "float32";
  bool half_features = true;     // keyframe features stored in fp16 on CUDA (network.half_features)
  bool count_cuda_syncs = true;  // on CUDA: a third run counting every CUDA synchronisation
  uint64_t seed = 0;
  void check() const;  // throws fslam::Error naming the option
};

// Synchronisations over the tracked frames of one kind.
struct SyncCount {
  int64_t frames = 0;
  int64_t total = 0;
  int64_t max = 0;
  double mean() const { return frames > 0 ? static_cast<double>(total) / frames : 0; }
};

// Synchronisations of one run by kind of tracked frame, and in finish().
struct SyncProfile {
  SyncCount non_keyframe, keyframe_before_init, keyframe_init, keyframe_frontend;
  int64_t finish = 0;
  int64_t total() const {
    return non_keyframe.total + keyframe_before_init.total + keyframe_init.total + keyframe_frontend.total + finish;
  }
};

struct SlamBenchResult {
  std::string device_name;
  std::string flow_source;             // FlowSource::name() of the runs
  std::shared_ptr<FlowSource> source;  // the timed run's source, for its own statistics
  int threads = 0;
  int64_t frames = 0;          // frames the driver counted (RunStats::frames)
  int64_t keyframes_made = 0;  // keyframes the interval rule made
  int64_t keyframes = 0;       // kept at the end
  int64_t removed_keyframes = 0;
  double track_seconds = 0;   // the track() calls of the unobserved run
  double finish_seconds = 0;  // its finish(): global BA, filler, results on the host
  double total_seconds() const { return track_seconds + finish_seconds; }
  double fps() const { return total_seconds() > 0 ? frames / total_seconds() : 0; }
  double tracking_fps() const { return track_seconds > 0 ? frames / track_seconds : 0; }
  // The driver's stages (RunStats::times, s) and the network's (StageProfiler, exclusive ms; "other" is the
  // observed run's time outside every network stage) with their call counts.
  std::map<std::string, double> driver_seconds;
  std::map<std::string, double> network_ms;
  std::map<std::string, int64_t> network_calls;
  double observed_seconds = 0;   // track + finish of the run the profiler observed
  double peak_mib = 0;           // net::PeakMemory over the unobserved run (negative: not measurable)
  SyncProfile host_syncs;        // the counted reads (host_sync.h: the driver's and the core's) in the unobserved run
  int64_t stats_host_syncs = 0;  // RunStats::host_syncs of that run (the same total)
  bool cuda_syncs_counted = false;
  SyncProfile cuda_syncs;  // every CUDA synchronisation (LibTorch's sync debug mode), CUDA only
};

// make_source empty: the network flow source (random weights, options.prior and the dtypes); else the caller's
// source, and the network options are not used.
SlamBenchResult run_slam_benchmark(const SlamBenchOptions& options, const BenchFlowSourceFactory& make_source = {});
std::string slam_benchmark_markdown(const SlamBenchResult& result, const SlamBenchOptions& options);

}  // namespace fslam::slam
