#include "fslam/slam/slam_system.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>

#include "fslam/slam/frame_distance.h"
#include "fslam/slam/graph_update.h"
#include "fslam/slam/host_sync.h"
#include "fslam/slam/next_keyframe.h"
#include "fslam/slam/proximity_edges.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

using Clock = std::chrono::steady_clock;

// Adds the time from construction to destruction to a stage's total.
class StageTimer {
 public:
  explicit StageTimer(double& total) : total_(total), start_(Clock::now()) {}
  ~StageTimer() { total_ += std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  double& total_;
  Clock::time_point start_;
};

// Band edges of the initialisation: every pair within this many keyframes (DROID-SLAM's neighbourhood factors).
constexpr int64_t kInitRadius = 3;
// Proximity edges of the initialisation (radius, nms); the threshold is the frontend's.
constexpr int64_t kInitProximityRadius = 2, kInitProximityNms = 2;
// droid_frontend.py __initialize passes no beta to add_proximity_factors: its default 0.25, not the frontend's.
constexpr double kInitProximityBeta = 0.25;
// After the initialisation, edges from the oldest keyframes are dropped: those from slots before size − this.
constexpr int64_t kInitKeptKeyframes = 4;
// The frontend considers proximity edges from the newest this-many keyframes.
constexpr int64_t kFrontendNewest = 5;
// Redundancy test: keyframe size − 3 goes when keyframes size − 4 and size − 2 are this close (in keyframe_thresh).
constexpr int64_t kRemovalOffset = 3;
constexpr double kRemovalFactor = 2.0;

at::Tensor identity_pose(const c10::Device& device) {
  at::Tensor pose = at::zeros({7}, at::TensorOptions().dtype(at::kFloat).device(device));
  pose[6].fill_(1.0);
  return pose;
}

c10::Device device_of(const std::shared_ptr<FlowSource>& source) {
  return source != nullptr ? source->device() : c10::Device(c10::kCPU);
}

// [3, H, W] uint8 → [3, H/8, W/8] uint8 by 8×8 averaging (the grid's colours).
at::Tensor grid_colour(const at::Tensor& image) {
  return at::avg_pool2d(image.to(at::kFloat).unsqueeze(0), 8).squeeze(0).round().clamp(0, 255).to(at::kByte);
}

// The system alone is handed a reader of the frames only at finish(): auto is online here (resolve_filler_mode).
SlamOptions with_filler_mode_resolved(SlamOptions options) {
  if (options.filler.mode == FillerMode::kAuto) options.filler.mode = resolve_filler_mode(FillerMode::kAuto, false);
  return options;
}

}  // namespace

SlamSystem::SlamSystem(SlamOptions options, std::shared_ptr<FlowSource> source, int64_t height, int64_t width)
    : options_(with_filler_mode_resolved(std::move(options))),
      source_(std::move(source)),
      height_(height),
      width_(width),
      buffer_(options_.buffer, height / 8, width / 8, device_of(source_)),
      filler_(options_.filler) {
  options_.check();
  FSLAM_CHECK(source_ != nullptr, "SlamSystem needs a flow source");
  FSLAM_CHECK(height > 0 && width > 0 && height % 8 == 0 && width % 8 == 0,
              "SLAM working size must be positive multiples of 8, got ", height, "x", width);
}

bool SlamSystem::track(const data::Frame& frame) {
  FSLAM_CHECK(!finished_, "SlamSystem::track called after finish()");
  if (stopped_) return false;
  if (!started_) {
    start_ = Clock::now();
    syncs_at_start_ = host_syncs();
    started_ = true;
  }
  FSLAM_CHECK(frame.image.dim() == 3 && frame.height() == height_ && frame.width() == width_, "frame ", frame.index,
              " has size ", frame.image.sizes(), ", the SLAM system runs at ", height_, "x", width_);
  FSLAM_CHECK(frame.intrinsics.defined() && frame.intrinsics.numel() == 4, "frame ", frame.index, " has no intrinsics");
  const at::Tensor grid_intrinsics = upload(frame.intrinsics.to(at::kFloat).view({4}) / 8.0, buffer_.device());

  FrameEncoding encoding;
  double flow = 0;
  {
    StageTimer timer(times_.motion_filter);
    encoding = source_->encode(frame, grid_intrinsics);
    if (buffer_.size() > 0) flow = source_->motion(buffer_.encoding(buffer_.size() - 1), encoding, grid_intrinsics);
  }
  tracked_.push_back({frame.index, flow});
  if (buffer_.size() == 0) {
    tracked_.back().keyframe = true;
    add_keyframe(frame, std::move(encoding), grid_intrinsics);
    return true;
  }
  const bool fill_online = options_.filler.mode != FillerMode::kFinal;
  if (!(flow > options_.motion_thresh)) {  // motion_filter.py: a keyframe when the mean flow is > thresh
    // Final mode keeps no encoding: the frame is read again after the global BA.
    filler_.add_pending(frame.index, frame.timestamp, fill_online ? std::move(encoding) : FrameEncoding{},
                        grid_intrinsics);
    if (fill_online && filler_.overflowing()) {
      StageTimer timer(times_.filler);
      filler_.fill(*source_, buffer_);
    }
    return true;
  }
  if (buffer_.full()) {
    stopped_ = true;
    message_ = "keyframe buffer full: frame " + std::to_string(frame.index) + " needs keyframe " +
               std::to_string(buffer_.size() + 1) + " but slam.buffer = " + std::to_string(buffer_.capacity()) +
               "; stopped here and kept everything so far (raise slam.buffer, or use input.stride)";
    filler_.add_pending(frame.index, frame.timestamp, fill_online ? std::move(encoding) : FrameEncoding{},
                        grid_intrinsics);
    return false;
  }
  tracked_.back().keyframe = true;
  add_keyframe(frame, std::move(encoding), grid_intrinsics);
  {
    StageTimer timer(times_.frontend);
    if (!initialized_ && buffer_.size() == options_.warmup) {
      initialize();
    } else if (initialized_) {
      frontend_update();
    }
  }
  if (initialized_ && fill_online) {
    StageTimer timer(times_.filler);
    filler_.fill(*source_, buffer_);
  }
  if (initialized_ && options_.backend.every > 0 && !options_.backend.passes.empty() &&
      keyframes_added_ % options_.backend.every == 0) {
    StageTimer timer(times_.backend);
    backend_pass(options_.backend.passes.back());
  }
  return true;
}

void SlamSystem::add_untracked(const data::Frame& frame) {
  FSLAM_CHECK(!finished_, "SlamSystem::add_untracked called after finish()");
  FSLAM_CHECK(options_.filler.mode == FillerMode::kFinal, "frame ", frame.index,
              " is not tracked (slam.track_stride), which needs filler.mode final to pose it");
  FSLAM_CHECK(buffer_.size() > 0, "frame ", frame.index, " comes before the first tracked frame");
  FSLAM_CHECK(frame.intrinsics.defined() && frame.intrinsics.numel() == 4, "frame ", frame.index, " has no intrinsics");
  filler_.add_pending(frame.index, frame.timestamp, FrameEncoding{},
                      upload(frame.intrinsics.to(at::kFloat).view({4}) / 8.0, buffer_.device()));
}

void SlamSystem::add_keyframe(const data::Frame& frame, FrameEncoding encoding, const at::Tensor& grid_intrinsics) {
  {
    StageTimer timer(times_.motion_filter);  // the keyframe's share of the encoder
    source_->encode_keyframe(frame, encoding);
  }
  const int64_t n = buffer_.size();
  KeyframeData keyframe;
  keyframe.frame_index = frame.index;
  keyframe.timestamp = frame.timestamp;
  // Once initialised, DROID-SLAM's next state (next_keyframe.h). Before: the newest pose (identity, nothing is
  // optimised yet) and unit inverse depth.
  keyframe.pose = n == 0 ? identity_pose(buffer_.device()) : buffer_.poses()[n - 1].clone();
  if (initialized_) {
    KeyframeGuess guess = next_keyframe_guess(buffer_, options_);
    keyframe.pose = guess.pose;
    keyframe.disp = guess.disp;
  } else {
    keyframe.disp = at::ones({buffer_.grid_height(), buffer_.grid_width()},
                             at::TensorOptions().dtype(at::kFloat).device(buffer_.device()));
  }
  keyframe.intrinsics = grid_intrinsics;
  keyframe.colour = upload(grid_colour(frame.image), buffer_.device());
  keyframe.encoding = std::move(encoding);
  buffer_.append(std::move(keyframe));
  filler_.add_keyframe(frame.index, frame.timestamp);
  ++keyframes_added_;
}

void SlamSystem::mark_removed(int64_t frame_index) {
  // Frame indices increase along tracked_, so the removed keyframe's row is found by bisection.
  const auto row = std::lower_bound(tracked_.begin(), tracked_.end(), frame_index,
                                    [](const TrackedFrame& f, int64_t index) { return f.frame_index < index; });
  if (row != tracked_.end() && row->frame_index == frame_index) row->removed = true;
}

void SlamSystem::initialize() {
  const int64_t t = buffer_.size();
  for (int64_t i = 0; i < t; ++i) {
    for (int64_t j = std::max<int64_t>(0, i - kInitRadius); j < i; ++j) {
      graph_.add(i, j);
      graph_.add(j, i);
    }
  }
  GraphUpdateOptions update;
  update.iterations = options_.frontend.init_iterations;
  update.first_free_pose = 1;
  update.ba = options_.frontend.ba;
  update.memory_efficient = options_.frontend.alt_corr;
  update.use_inactive = true;
  update_graph(*source_, buffer_, graph_, update);
  const ProximityOptions proximity{kInitProximityRadius, kInitProximityNms, options_.frontend.proximity.thresh};
  // Under the frontend's budget, as DROID-SLAM's graph applies its max_factors there too (no edge is removed).
  for (const auto& [i, j] : proximity_edges(buffer_, graph_, 0, 0, proximity, kInitProximityBeta,
                                            options_.frontend.max_edges, source_->reach())) {
    graph_.add(i, j);
  }
  update_graph(*source_, buffer_, graph_, update);
  graph_.remove_if([&](const GraphEdge& e) { return e.i < t - kInitKeptKeyframes; }, /*store=*/true);
  initialized_ = true;
}

void SlamSystem::frontend_update() {
  const FrontendOptions& f = options_.frontend;
  const int64_t t = buffer_.size();
  graph_.remove_if([&](const GraphEdge& e) { return e.age > f.max_age; }, /*store=*/true);
  const auto added = proximity_edges(buffer_, graph_, t - kFrontendNewest, t - f.window, f.proximity, options_.beta,
                                     f.max_edges, source_->reach());
  for (const auto& [i, j] : added) graph_.add(i, j);
  // factor_graph.py add_factors(remove=True): the oldest edges go (stored) so that the new ones and the youngest old
  // ones make max_factors; the new edges all stay.
  graph_.keep_youngest(std::max<int64_t>(f.max_edges, static_cast<int64_t>(added.size())));

  GraphUpdateOptions update;
  update.iterations = f.iterations;
  update.ba = f.ba;
  update.memory_efficient = options_.frontend.alt_corr;
  update.geometry_after_first = true;
  update.use_inactive = true;
  update_graph(*source_, buffer_, graph_, update);

  if (t > kRemovalOffset) {
    const at::Tensor distance =  // on the host
        frame_distance(buffer_.poses(), buffer_.disps(), buffer_.intrinsics(), at::tensor({t - 4}, at::kLong),
                       at::tensor({t - 2}, at::kLong), options_.beta, true);
    const double d = distance.item<double>();
    tracked_.back().redundancy_distance = d;  // the frame that made keyframe t − 1
    if (d < kRemovalFactor * options_.keyframe_thresh && within_reach(t - 4, t - 2)) {
      const int64_t slot = t - kRemovalOffset;
      mark_removed(buffer_.frame_index(slot));
      filler_.on_keyframe_removed(buffer_, slot);
      graph_.remove_slot(slot);
      buffer_.remove(slot);
      ++removed_keyframes_;
      return;
    }
  }
  update.iterations = f.extra_iterations;
  update.geometry_after_first = false;
  update_graph(*source_, buffer_, graph_, update);
}

bool SlamSystem::within_reach(int64_t slot_a, int64_t slot_b) const {
  const double reach = source_->reach();
  if (!std::isfinite(reach)) return true;
  const at::Tensor full = frame_distance(buffer_.poses(), buffer_.disps(), buffer_.intrinsics(),
                                         at::tensor({slot_a}, at::kLong), at::tensor({slot_b}, at::kLong), 1.0, true);
  return full.item<double>() <= reach;
}

void SlamSystem::backend_pass(int64_t iterations) {
  if (buffer_.size() < 2) return;
  // droid_backend.py: video.normalize() before every global BA of a monocular map. The filler's relative poses
  // follow the keyframes' baselines (trajectory_filler.h), so they stay consistent.
  buffer_.normalize_scale();
  FactorGraph global;
  for (const auto& [i, j] : proximity_edges(buffer_, global, 0, 0, options_.backend.proximity, options_.beta,
                                            options_.backend.edges_per_keyframe * buffer_.size(), source_->reach())) {
    global.add(i, j);
  }
  GraphUpdateOptions update;
  update.iterations = iterations;
  update.first_free_pose = 1;
  update.ba = options_.backend.ba;
  update.memory_efficient = true;
  update_graph(*source_, buffer_, global, update);
}

SlamResult SlamSystem::finish(const TrajectoryFiller::FrameReplay& replay) {
  FSLAM_CHECK(!finished_, "SlamSystem::finish called twice");
  finished_ = true;
  if (!started_) {
    start_ = Clock::now();
    syncs_at_start_ = host_syncs();
  }
  if (!initialized_ && buffer_.size() >= 2) {
    StageTimer timer(times_.frontend);
    initialize();
  }
  if (initialized_) {
    StageTimer timer(times_.backend);
    for (const int64_t pass : options_.backend.passes) backend_pass(pass);
  }
  {
    StageTimer timer(times_.filler);
    filler_.fill(*source_, buffer_, replay);
  }
  SlamResult result;
  result.frames = filler_.resolve(buffer_);
  result.tracked = tracked_;
  // The map on the host, one read per tensor (copies: the buffer's own storage is never handed out).
  const at::Tensor poses = read_to_host(buffer_.poses(), at::kDouble).clone();
  const at::Tensor disps = read_to_host(buffer_.disps(), at::kFloat).clone();
  const at::Tensor intrinsics = read_to_host(buffer_.intrinsics(), at::kFloat).clone();
  const at::Tensor colours = read_to_host(buffer_.colours(), at::kByte).clone();
  for (int64_t s = 0; s < buffer_.size(); ++s) {
    SlamKeyframe keyframe;
    keyframe.frame_index = buffer_.frame_index(s);
    keyframe.timestamp = buffer_.timestamp(s);
    keyframe.cam_from_world = poses[s];
    keyframe.disp = disps[s];
    keyframe.intrinsics = intrinsics[s];
    keyframe.colour = colours[s];
    result.keyframes.push_back(std::move(keyframe));
  }
  base::RunStats& stats = result.stats;
  stats.frames = filler_.frames();
  stats.keyframes = buffer_.size();
  stats.removed_keyframes = removed_keyframes_;
  stats.edges = graph_.size();
  stats.times = times_;
  stats.seconds = std::chrono::duration<double>(Clock::now() - start_).count();
  stats.peak_rss_bytes = peak_rss_bytes();
  stats.peak_cuda_bytes = peak_cuda_bytes(buffer_.device());
  stats.host_syncs = host_syncs() - syncs_at_start_;
  stats.flow_source = source_->name();
  stats.message = message_;
  result.complete = !stopped_;
  return result;
}

}  // namespace fslam::slam
