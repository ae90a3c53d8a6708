#include "fslam/slam/classical_flow_source.h"

#include <ATen/ATen.h>

#include <chrono>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "fslam/ba/bundle_adjustment.h"
#include "fslam/geom/projective.h"
#include "fslam/slam/robust_reweighting.h"
#include "fslam/util/check.h"
#include "fslam/util/option_table.h"

namespace fslam::slam {
namespace {

// Encoding layout: {grey image [H, W] uint8, grid texture [h, w] float32, frame index [] int64}.
constexpr size_t kGrey = 0, kTexture = 1, kIndex = 2;

const FrameEncoding& checked(const FrameEncoding* encoding) {
  FSLAM_CHECK(encoding != nullptr && encoding->size() == 3 && (*encoding)[kGrey].defined(),
              "classical flow source: a frame has no classical encoding");
  return *encoding;
}

int64_t index_of(const FrameEncoding& encoding) {
  return encoding[kIndex].item<int64_t>();  // a host tensor: the source runs on the CPU
}

ClassicalFlowOptions checked_options(ClassicalFlowOptions options) {
  classical_flow_options_table().check(options, "classical");
  return options;
}

// The flow the update's current poses and depths induce on edge k and on its reverse ([h, w, 2] float32 each); zero
// where a point is behind the other camera. Only this edge's two directions are projected (the update's other edges
// are not: projecting all of them for each new edge was 0.42 s of a 21 s run of fslam synth seed 43).
PairFlowGuess induced_flow(const GraphUpdate& update, int64_t k) {
  const int64_t h = update.disps.size(2), w = update.disps.size(3);
  const at::Tensor i = update.ii.narrow(0, k, 1), j = update.jj.narrow(0, k, 1);
  const geom::EdgeProjection projection =
      geom::project_edges(update.poses, update.disps, update.intrinsics, at::cat({i, j}), at::cat({j, i}), false);
  const at::Tensor flow = projection.coords[0] - geom::pixel_grid(h, w, projection.coords.options());
  const at::Tensor usable = projection.in_front[0] & at::isfinite(flow).all(-1);
  const at::Tensor induced = at::where(usable.unsqueeze(-1), flow, at::zeros_like(flow)).to(at::kFloat);
  return {induced[0], induced[1]};
}

}  // namespace

const util::OptionTable<ClassicalFlowOptions>& classical_flow_options_table() {
  using util::at_least;
  using util::greater_than;
  using util::in_range;
  static const util::OptionTable<ClassicalFlowOptions> table = [] {
    util::OptionTable<ClassicalFlowOptions> t;
    t.add_enum("preset", &ClassicalFlowOptions::preset,
               {{"ultrafast", DisPreset::kUltrafast}, {"fast", DisPreset::kFast}, {"medium", DisPreset::kMedium}},
               "DIS optical flow preset (OpenCV): ultrafast | fast | medium (slower, more accurate)")
        .add("refinement_iterations", &ClassicalFlowOptions::refinement_iterations,
             "DIS variational refinement iterations per pyramid level; -1: the preset's (ultrafast 0, fast and medium "
             "5)",
             at_least(-1))
        .add("consistency_thresh", &ClassicalFlowOptions::consistency_thresh,
             "px (working resolution): allowed |forward + backward| flow, plus consistency_relative * |flow|",
             at_least(0.0))
        .add("consistency_relative", &ClassicalFlowOptions::consistency_relative,
             "fraction of the flow's magnitude added to consistency_thresh", at_least(0.0))
        .add("photometric_thresh", &ClassicalFlowOptions::photometric_thresh,
             "grey levels: allowed difference of a pixel and its warped match (after gain compensation)",
             greater_than(0.0))
        .add("min_texture", &ClassicalFlowOptions::min_texture,
             "grey levels/px: a grid pixel with less structure-tensor texture gets confidence 0", at_least(0.0))
        .add("min_valid_fraction", &ClassicalFlowOptions::min_valid_fraction,
             "a grid pixel with fewer trusted pixels in its window gets confidence 0", in_range(0.0, 1.0))
        .add("reach", &ClassicalFlowOptions::reach,
             "grid px: largest full image motion between two frames asked of DIS (no edge beyond it, no keyframe "
             "removal leaving a wider gap); 0: no limit",
             at_least(0.0))
        .add("cache_pairs", &ClassicalFlowOptions::cache_pairs,
             "ordered frame pairs whose grid flow is kept for later graphs (16*h*w bytes each)", at_least(1))
        .add("robust", &ClassicalFlowOptions::robust,
             "scale each update's confidences by the Cauchy loss's weight of the residual at the current map")
        .add("robust_floor", &ClassicalFlowOptions::robust_floor,
             "grid px: least per-edge Cauchy scale (the scale is 2.03 x the edge's median residual)", greater_than(0.0))
        .add("converged_decrease", &ClassicalFlowOptions::converged_decrease,
             "fraction: an update whose BA lowers the cost by less ends the updates of its call (the targets are "
             "fixed); 0: every update runs",
             in_range(0.0, 1.0));
    return t;
  }();
  return table;
}

ClassicalFlowSource::ClassicalFlowSource(ClassicalFlowOptions options)
    : options_(checked_options(std::move(options))),
      forward_dis_(options_.preset, options_.refinement_iterations),
      backward_dis_(options_.preset, options_.refinement_iterations),
      cache_(options_.cache_pairs) {}

FrameEncoding ClassicalFlowSource::encode(const data::Frame& frame, const at::Tensor&) {
  const at::Tensor& image = frame.image;
  FSLAM_CHECK(image.defined() && image.dim() == 3 && image.size(0) == 3 && image.scalar_type() == at::kByte,
              "classical flow source: frame ", frame.index, "'s image must be [3, H, W] uint8 RGB, got ",
              image.defined() ? image.sizes() : at::IntArrayRef{}, " ",
              image.defined() ? c10::toString(image.scalar_type()) : "undefined");
  const int64_t height = image.size(1), width = image.size(2);
  const at::Tensor rgb = image.to(at::kCPU).permute({1, 2, 0}).contiguous();
  const cv::Mat rgb_mat(static_cast<int>(height), static_cast<int>(width), CV_8UC3,
                        const_cast<uint8_t*>(rgb.data_ptr<uint8_t>()));
  at::Tensor grey = at::empty({height, width}, at::kByte);
  cv::Mat grey_mat(static_cast<int>(height), static_cast<int>(width), CV_8UC1, grey.data_ptr<uint8_t>());
  cv::cvtColor(rgb_mat, grey_mat, cv::COLOR_RGB2GRAY);  // writes into grey: same size and type
  return {grey, grid_texture(grey), at::scalar_tensor(frame.index, at::kLong)};
}

double ClassicalFlowSource::reach() const {
  return options_.reach > 0 ? options_.reach : std::numeric_limits<double>::infinity();
}

GridFlow ClassicalFlowSource::pair(const FrameEncoding& from, const FrameEncoding& to, const PairFlowGuess& guess) {
  const int64_t i = index_of(from), j = index_of(to);
  if (const GridFlow* kept = cache_.find(i, j)) {
    ++stats_.cache_hits;
    return *kept;
  }
  const at::Tensor& grey_i = from[kGrey];
  const at::Tensor& grey_j = to[kGrey];
  FSLAM_CHECK(grey_i.sizes() == grey_j.sizes(), "classical flow source: frame ", i, " is ", grey_i.size(0), "x",
              grey_i.size(1), " but frame ", j, " is ", grey_j.size(0), "x", grey_j.size(1),
              "; every frame needs the working resolution");
  FSLAM_CHECK(i != j, "classical flow source: an edge from frame ", i, " to itself");
  const auto start = std::chrono::steady_clock::now();
  PairFlow both =
      classical_pair_flow(forward_dis_, backward_dis_, grey_i, grey_j, from[kTexture], to[kTexture], options_, guess);
  stats_.pair_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ++stats_.pairs_computed;
  cache_.insert(j, i, std::move(both.backward));
  cache_.insert(i, j, both.forward);
  return both.forward;
}

double ClassicalFlowSource::motion(const FrameEncoding& keyframe, const FrameEncoding& frame, const at::Tensor&) {
  const int64_t k = index_of(checked(&keyframe)), f = index_of(checked(&frame));
  const PairFlowGuess guess = k == last_keyframe_ && f != last_frame_ ? last_motion_ : PairFlowGuess{};
  const GridFlow flow = pair(keyframe, frame, guess);
  last_keyframe_ = k;
  last_frame_ = f;
  const at::Tensor* forward = cache_.find_filled(k, f);  // pair() has just kept (k, f), also in a cache of 1 pair
  FSLAM_CHECK(forward != nullptr, "classical flow source: the pair (", k, ", ", f, ") left the cache");
  last_motion_.forward = *forward;
  const at::Tensor* back = cache_.find_filled(f, k);
  last_motion_.backward = back != nullptr ? *back : at::Tensor();
  const int64_t h = flow.target.size(0), w = flow.target.size(1);
  const at::Tensor coords0 = geom::pixel_grid(h, w, flow.target.options());
  const at::Tensor weight = flow.weight.select(-1, 0);
  const double total = weight.sum().item<double>();
  if (total == 0) return 0.0;  // nothing could be measured (no texture): no evidence of motion
  return ((flow.target - coords0).norm(2, -1) * weight).sum().item<double>() / total;
}

PairFlowGuess ClassicalFlowSource::guess(const GraphUpdate& update, int64_t k) {
  const int64_t a = update.ii[k].item<int64_t>(), b = update.jj[k].item<int64_t>();
  const int64_t step = b > a ? 1 : -1;
  std::vector<at::Tensor> forward, backward;
  for (int64_t s = a; s != b && std::abs(b - a) >= 2; s += step) {
    const int64_t from = index_of(checked(update.encodings.at(s))),
                  to = index_of(checked(update.encodings.at(s + step)));
    const at::Tensor* there = cache_.find_filled(from, to);
    const at::Tensor* back = cache_.find_filled(to, from);
    if (there == nullptr || back == nullptr) break;
    forward.push_back(*there);
    backward.insert(backward.begin(), *back);
  }
  if (!forward.empty() && static_cast<int64_t>(forward.size()) == std::abs(b - a))
    return {composed_grid_flow(forward), composed_grid_flow(backward)};
  return induced_flow(update, k);
}

void ClassicalFlowSource::update(GraphUpdate& update) {
  const int64_t e = update.ii.size(0);
  FSLAM_CHECK(static_cast<int64_t>(update.edge_states.size()) == e, "classical flow source: ", e, " edges but ",
              update.edge_states.size(), " edge states");
  const at::Tensor ii = update.ii.to(at::kLong).contiguous(), jj = update.jj.to(at::kLong).contiguous();
  const int64_t* from = ii.data_ptr<int64_t>();
  const int64_t* to = jj.data_ptr<int64_t>();
  const int64_t h = update.disps.size(2), w = update.disps.size(3);
  std::vector<at::Tensor> targets, weights;
  for (int64_t k = 0; k < e; ++k) {
    EdgeFlowState* state = update.edge_states[k];
    if (state != nullptr && state->target.defined() && state->weight.defined()) {
      // The images of an edge never change: its target is the one computed when it joined the graph.
      ++stats_.edge_reuses;
      targets.push_back(state->target);
      weights.push_back(state->weight);
      continue;
    }
    const FrameEncoding& source = checked(update.encodings.at(from[k]));
    const FrameEncoding& target = checked(update.encodings.at(to[k]));
    const bool cached = cache_.find(index_of(source), index_of(target)) != nullptr;
    const GridFlow flow = pair(source, target, cached ? PairFlowGuess{} : guess(update, k));
    FSLAM_CHECK(flow.target.size(0) == h && flow.target.size(1) == w, "classical flow source: the frames' grid is ",
                flow.target.size(0), "x", flow.target.size(1), " but the graph's depths are ", h, "x", w);
    if (state != nullptr) {
      state->target = flow.target;
      state->weight = flow.weight;
    }
    targets.push_back(flow.target);
    weights.push_back(flow.weight);
  }
  ba::BaProblem problem;
  problem.poses = update.poses;
  problem.disps = update.disps;
  problem.intrinsics = update.intrinsics;
  problem.ii = update.ii;
  problem.jj = update.jj;
  problem.target = at::stack(targets).unsqueeze(0);
  problem.weight = at::stack(weights).unsqueeze(0);
  if (update.inactive_ii.defined() && update.inactive_ii.numel() > 0) {
    problem.ii = at::cat({update.inactive_ii, update.ii});
    problem.jj = at::cat({update.inactive_jj, update.jj});
    problem.target = at::cat({update.inactive_target.to(at::kFloat), problem.target}, 1);
    problem.weight = at::cat({update.inactive_weight.to(at::kFloat), problem.weight}, 1);
  }
  if (options_.robust) {
    problem.weight = cauchy_reweighted_at_map(problem.weight, problem.target, update.poses, update.disps,
                                              update.intrinsics, problem.ii, problem.jj, options_.robust_floor);
  }
  const auto start = std::chrono::steady_clock::now();
  const ba::BaResult solved = ba::bundle_adjust(problem, update.ba);
  stats_.ba_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  update.poses = solved.poses;
  update.disps = solved.disps;
  const std::vector<double>& cost = solved.summary.cost;
  if (options_.converged_decrease > 0 && cost.size() >= 2 && cost.front() > 0)
    update.converged = (cost.front() - cost.back()) < options_.converged_decrease * cost.front();
}

}  // namespace fslam::slam
