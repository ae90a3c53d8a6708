// The classical flow source (`--flow-source classical`): SLAM without trained weights, on OpenCV's DIS optical flow
// (docs/slam.md "The classical flow source"; issue 31).
//
// encode() keeps a frame's grey image (the RGB image's luma, cv::cvtColor) and its texture on the grid
// (grid_texture). An edge (i, j) gets the grid target and confidence of classical_pair_flow.h: DIS flow both ways at
// the working resolution, forward–backward and photometric checks, pooled onto the 1/8 grid in the oracle's
// convention (grid pixel u is working pixel 8·u). The motion filter's value is the confidence-weighted mean of that
// pair's grid flow magnitude, so a new keyframe's first edge reuses it; its DIS starts from the previous frame's flow
// against the same keyframe (temporal propagation), since the motion since that frame is small where the motion
// since the keyframe may not be.
//
// DIS starts a pair from a guess (PairFlowGuess): the flows of the consecutive keyframes between its frames
// composed, or the flow the map induces, so wide-baseline edges stay within DIS's reach. A pair is computed once: an
// edge keeps its target and confidence in its EdgeFlowState for its lifetime in a graph (update iterations then only
// re-run the BA with those fixed targets), and the source keeps the last `cache_pairs` ordered pairs by frame index for
// later graphs (the backend's, the filler's; pair_flow_cache.h). One computation gives both directions of the pair
// (two DIS runs, on two threads when runtime.threads > 1).
// Each update scales the edges' stored confidences by the Cauchy loss's weight of their residual at the current map
// (`robust`, robust_reweighting.h): fixed targets have no network to re-weigh them.
// stats() counts what was computed and reused.
//
// Bad input: an image that is not [3, H, W] uint8 is an error naming the frame; frames of different sizes are an
// error naming both; a textureless (e.g. uniform grey) image gives confidence 0 everywhere, so its motion is 0 and
// its edges do not move the BA.
#pragma once

#include <cstdint>
#include <string>

#include "fslam/slam/classical_pair_flow.h"
#include "fslam/slam/flow_source.h"
#include "fslam/slam/pair_flow_cache.h"

namespace fslam::util {
template <typename Options>
class OptionTable;
}  // namespace fslam::util

namespace fslam::slam {

// The keys of ClassicalFlowOptions (`classical.*` in a `fslam slam` config; slam_config.h).
const util::OptionTable<ClassicalFlowOptions>& classical_flow_options_table();

struct ClassicalFlowStats {
  int64_t pairs_computed = 0;  // pairs whose flow was computed (each: two DIS runs, both directions)
  int64_t cache_hits = 0;      // edges and motion-filter pairs served by the pair cache
  int64_t edge_reuses = 0;     // edge updates that reused their edge's stored target (no lookup at all)
  double pair_seconds = 0;     // wall time computing pairs (DIS both ways, the checks, the pooling)
  double ba_seconds = 0;       // wall time in the BA of update()
};

class ClassicalFlowSource final : public FlowSource {
 public:
  explicit ClassicalFlowSource(ClassicalFlowOptions options = {});  // throws fslam::Error for bad options
  FrameEncoding encode(const data::Frame& frame, const at::Tensor& grid_intrinsics) override;
  void encode_keyframe(const data::Frame&, FrameEncoding&) override {}  // encode() keeps all a frame needs
  double motion(const FrameEncoding& keyframe, const FrameEncoding& frame, const at::Tensor& grid_intrinsics) override;
  void update(GraphUpdate& update) override;
  std::string name() const override { return "classical"; }
  double reach() const override;

  const ClassicalFlowStats& stats() const { return stats_; }
  const ClassicalFlowOptions& options() const { return options_; }

 private:
  // The grid flow of the ordered pair (from, to): the cache's, or computed from `guess` (both directions cached).
  GridFlow pair(const FrameEncoding& from, const FrameEncoding& to, const PairFlowGuess& guess = {});
  // DIS's starting point for edge k of an update whose pair is not cached (classical_pair_flow.h, PairFlowGuess):
  // the composed flows of the cached pairs of consecutive frames between its ends where all are cached (the motion
  // filter's pairs of consecutive keyframes), else the flow the update's current poses and depths induce on it.
  PairFlowGuess guess(const GraphUpdate& update, int64_t k);

  ClassicalFlowOptions options_;
  // One DIS per direction of a pair: with more than one intra-op thread (runtime.threads) both run at once.
  DisFlow forward_dis_, backward_dis_;
  PairFlowCache cache_;
  ClassicalFlowStats stats_;
  // The motion filter's last pair (keyframe index, frame index; −1: none) and its flows, the next frame's guess.
  int64_t last_keyframe_ = -1, last_frame_ = -1;
  PairFlowGuess last_motion_;
};

}  // namespace fslam::slam
