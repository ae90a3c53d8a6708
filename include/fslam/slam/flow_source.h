// Where the SLAM driver's correspondences come from (`--flow-source network|oracle`).
//
// A flow source prepares every frame once (encode: what matching needs), completes the frames that become keyframes
// (encode_keyframe: what an edge's source frame needs, e.g. the network's context), measures the motion of a new
// frame against the last keyframe
// (motion filter: one update, mean flow magnitude in grid pixels), and performs one update iteration on a graph of
// frames: new targets and confidences on its edges, then `ba.steps` steps of the Bi-Consistent BA on the graph's
// poses and depths. The driver owns the frames' geometry; the source owns what it needs per frame (its encoding,
// stored in the keyframe buffer's slots) and per edge (EdgeFlowState, stored in the factor graph).
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "fslam/ba/options.h"
#include "fslam/data/frame.h"

namespace fslam::slam {

// What a flow source keeps of one frame: its own tensors (network: descriptor, GRU hidden state and input;
// oracle: ground-truth pose and inverse depth on the grid).
using FrameEncoding = std::vector<at::Tensor>;

// What a flow source carries on one edge across iterations (network: GRU hidden state [128, h, w], reliability mask
// [1, h, w]; every source: the last target and confidence [h, w, 2], which an edge removed from the graph keeps as
// an inactive edge); undefined on a new edge.
struct EdgeFlowState {
  at::Tensor hidden, mask, target, weight;
};

// One update's graph: frames k = 0..n−1 of a window (the first fixed_poses poses fixed), edges ii[e] → jj[e].
struct GraphUpdate {
  at::Tensor poses;       // [1, n, 7] float32 world→camera (updated in place by update())
  at::Tensor disps;       // [1, n, h, w] float32 inverse depth (updated)
  at::Tensor intrinsics;  // [1, n, 4] grid intrinsics
  at::Tensor ii, jj;      // [E] int64 in [0, n), on the host (the graph's bookkeeping is host-side)
  std::vector<const FrameEncoding*> encodings;  // n
  std::vector<EdgeFlowState*> edge_states;      // E
  // Edges that join the BA with stored targets and confidences and no update (DROID-SLAM's inactive edges,
  // factor_graph.py update(use_inactive=True)): inactive_ii/jj [F] int64 in [0, n) on the host,
  // inactive_target/weight [1, F, h, w, 2]; F = 0 (or undefined) for none.
  at::Tensor inactive_ii, inactive_jj, inactive_target, inactive_weight;
  ba::BaOptions ba;               // with fixed_poses
  bool memory_efficient = false;  // correlation without the stored volume (global BA)
  // Set by a source whose targets stay fixed when its last update's BA no longer lowered the cost by its
  // tolerance: further updates of this call would repeat nearly the same steps, so update_graph stops calling it.
  bool converged = false;
};

class FlowSource {
 public:
  virtual ~FlowSource() = default;
  // frame: image [3, H, W] uint8 at the working resolution; grid_intrinsics [4] float32 (working / 8).
  virtual FrameEncoding encode(const data::Frame& frame, const at::Tensor& grid_intrinsics) = 0;
  // Called once when `frame` (just encoded into `encoding`) becomes a keyframe: adds what the frames edges start
  // from need (DROID-SLAM motion_filter.py runs the context encoder only then). Only keyframes start edges.
  virtual void encode_keyframe(const data::Frame& frame, FrameEncoding& encoding) = 0;
  // Mean flow magnitude (grid px) from the keyframe's pixels into the new frame after one update.
  virtual double motion(const FrameEncoding& keyframe, const FrameEncoding& frame,
                        const at::Tensor& grid_intrinsics) = 0;
  // One iteration: targets and confidences on every edge, then BA on update.poses / update.disps.
  virtual void update(GraphUpdate& update) = 0;
  virtual std::string name() const = 0;
  // The largest image motion between two frames (grid px: their frame distance with β = 1, both ways) whose flow
  // this source measures reliably. The driver adds no proximity edge beyond it and keeps a keyframe whose removal
  // would leave its neighbours further apart (docs/slam.md, "The classical flow source"); ∞: no limit, DROID-SLAM's
  // rules.
  virtual double reach() const { return std::numeric_limits<double>::infinity(); }
  // Where the source computes: the driver keeps its keyframe buffer and per-frame state there (docs/slam_gpu.md).
  virtual c10::Device device() const { return c10::Device(c10::kCPU); }
};

}  // namespace fslam::slam
