// One pair of frames' correspondences on the SLAM grid from classical dense optical flow (the classical flow source,
// classical_flow_source.h; docs/slam.md "The classical flow source").
//
// For frames i and j (grey images at the working resolution) OpenCV's DIS (Kroeger et al., "Fast Optical Flow using
// Dense Inverse Search", ECCV 2016) gives the dense flows F = F_ij on the pixels of i and B = F_ji on those of j. A
// pixel x of i is trusted when
//   - it lands in view: x + F(x) lies inside frame j (a target outside cannot be measured, unlike the oracle's);
//   - forward and backward agree: ‖F(x) + B(x + F(x))‖ < consistency_thresh + consistency_relative·‖F(x)‖
//     (B sampled bilinearly). An occluded pixel's forward flow lands on the occluder, whose backward flow points
//     elsewhere, so occlusions fail this test (Sundaram, Brox, Keutzer, ECCV 2010 use the same check);
//   - it looks the same: |I_i(x) − g·I_j(x + F(x))| < photometric_thresh grey levels, with g the gain between the
//     frames over the consistent pixels (an exposure change is not a mismatch).
// The grid target of grid pixel u (working pixel 8·u: the grid intrinsics are the working ones / 8, as the oracle's
// convention) is u + F̄(u)/8, F̄ the mean flow of the trusted pixels in the 9×9 window centred on 8·u with weights
// (½, 1, …, 1, ½) per axis: a box of 8 exactly centred, so every working pixel counts once over the grid. The
// confidence (both components) is the trusted fraction of that window; 0 when the fraction is below
// min_valid_fraction (a mean of a few pixels at an occlusion boundary) or when frame i's texture there is below
// min_texture (DIS interpolates over textureless regions: its flow is a guess there, consistent or not). Untrusted
// grid pixels get the target u and confidence 0.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace fslam::slam {

// DIS's speed/accuracy presets (cv::DISOpticalFlow::PRESET_*): patch size, scales and refinement iterations.
enum class DisPreset { kUltrafast, kFast, kMedium };

struct ClassicalFlowOptions {
  DisPreset preset = DisPreset::kMedium;
  // DIS's variational refinement iterations per pyramid level; −1: the preset's (ultrafast 0, fast 5, medium 5).
  int64_t refinement_iterations = -1;
  // Forward–backward consistency: working-resolution px, plus this fraction of the flow's magnitude.
  double consistency_thresh = 1.0;
  double consistency_relative = 0.05;
  // Grey levels (0–255) of photometric difference after warping and gain compensation.
  double photometric_thresh = 20.0;
  // Square root of the smaller eigenvalue of frame i's mean structure tensor over a grid pixel's window, in grey
  // levels per px (Sobel gradients): below it, the grid pixel has no texture to measure flow on.
  double min_texture = 1.0;
  // A grid pixel's confidence is 0 when fewer of its window's pixels than this fraction are trusted.
  double min_valid_fraction = 0.5;
  // The largest image motion between two frames (grid px, frame distance with β = 1) that the driver asks the
  // source to measure (FlowSource::reach): beyond a few tens of working pixels DIS settles on a consistent but
  // wrong flow that no check rejects (docs/slam.md). 4 grid px = 32 working px. 0: no limit (DROID-SLAM's rules).
  double reach = 4.0;
  // Ordered pairs whose grid flow the source keeps for later graphs (least recently used go first); ≥ 1.
  int64_t cache_pairs = 4096;
  // Each update scales the edges' confidences by the Cauchy loss's weight of their residual at the current map
  // (robust_reweighting.h), with the per-edge scale floored at robust_floor grid px.
  bool robust = true;
  double robust_floor = 0.25;
  // > 0: an update whose BA lowered its cost by less than this fraction ends the updates of its call
  // (GraphUpdate::converged): the targets are fixed, so the next updates would change little (Ceres'
  // function_tolerance). 0: every update runs, as DROID-SLAM's fixed iteration counts.
  double converged_decrease = 0.01;
};

// The grid correspondences of one ordered pair (i, j).
struct GridFlow {
  at::Tensor target;  // [h, w, 2] float32 (x, y) grid px in frame j of grid pixel u of frame i
  at::Tensor weight;  // [h, w, 2] float32 in [0, 1], both components equal
};

// Both directions of a pair: one DIS run each way serves both, since each direction's check needs the other's flow.
struct PairFlow {
  GridFlow forward;   // i → j
  GridFlow backward;  // j → i
};

// The texture measure of min_texture on the grid: [h, w] float32 grey levels per px, for a grey image [H, W] uint8.
at::Tensor grid_texture(const at::Tensor& grey);

// DIS flow between two grey images of one size, with a fixed preset; the result depends on the images and the initial
// flow only, not on earlier calls. Not thread-safe (DIS keeps buffers).
class DisFlow {
 public:
  // refinement_iterations: as ClassicalFlowOptions (−1: the preset's).
  explicit DisFlow(DisPreset preset, int64_t refinement_iterations = -1);
  ~DisFlow();
  DisFlow(DisFlow&&) noexcept;
  DisFlow& operator=(DisFlow&&) noexcept;
  // grey_i, grey_j: [H, W] uint8; initial: [H, W, 2] float32 flow DIS starts from (undefined: zero). Returns the
  // flow on the pixels of i: [H, W, 2] float32 (dx, dy) px.
  at::Tensor operator()(const at::Tensor& grey_i, const at::Tensor& grey_j, const at::Tensor& initial = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A first guess of a pair's grid flow in both directions, [h, w, 2] float32 grid px each (undefined: zero). DIS's
// coarse-to-fine search reaches a few tens of pixels at 240×320; beyond that it settles on a consistent but too short
// flow (measured: 15 % short at 8 frames of `fslam synth`'s default motion), which no check rejects. Starting it from a
// guess within that reach keeps wide-baseline edges right.
struct PairFlowGuess {
  at::Tensor forward, backward;
};

// The pair's grid flow in both directions (two DIS runs, i → j by forward_dis and j → i by backward_dis: two
// instances, so that the directions can run on two intra-op threads; the result does not depend on the count).
// grey_*: [H, W] uint8 of one size (else fslam::Error naming both sizes); texture_*: grid_texture of each; the grid
// is H/8 × W/8.
PairFlow classical_pair_flow(DisFlow& forward_dis, DisFlow& backward_dis, const at::Tensor& grey_i,
                             const at::Tensor& grey_j, const at::Tensor& texture_i, const at::Tensor& texture_j,
                             const ClassicalFlowOptions& options, const PairFlowGuess& guess = {});

// A grid flow [h, w, 2] (grid px) whose untrusted pixels (weight 0) take the confidence-weighted mean of their
// neighbourhood (normalised convolution; the mean of all trusted pixels where none is near; zero without any).
at::Tensor filled_grid_flow(const GridFlow& flow);

// The flow of a chain of pairs a → b → … : grid flows [h, w, 2] applied in turn (each sampled bilinearly where the
// previous ones lead). Returns [h, w, 2] grid px.
at::Tensor composed_grid_flow(const std::vector<at::Tensor>& flows);

}  // namespace fslam::slam
