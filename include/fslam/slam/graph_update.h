// Runs update iterations of a factor graph on the keyframe buffer: the window is the slots [s0, size) with s0 the
// smallest slot on an edge; the poses of slots before `first_free_pose` are fixed (DROID-SLAM: by default
// max(1, min i + 1), so the oldest frame an edge starts from anchors the window and slot 0 fixes the gauge).
// With use_inactive, the inactive edges whose both ends are ≥ first_free_pose − 3 join every BA with their stored
// targets and confidences (DROID-SLAM factor_graph.py update(use_inactive=True)), the window widened to hold them.
#pragma once

#include <cstdint>

#include "fslam/ba/options.h"
#include "fslam/slam/factor_graph.h"
#include "fslam/slam/flow_source.h"
#include "fslam/slam/keyframe_buffer.h"

namespace fslam::slam {

struct GraphUpdateOptions {
  int64_t iterations = 1;
  int64_t first_free_pose = -1;  // −1: max(1, min i + 1)
  ba::BaOptions ba;
  bool memory_efficient = false;
  // The first iteration runs flow-only BA: the newest keyframe's depth is not yet optimised (DESIGN.md §7).
  bool geometry_after_first = false;
  bool use_inactive = false;
};

// Updates the buffer's poses and disps in place, the edges' flow states, and ages every edge by one per iteration.
void update_graph(FlowSource& source, KeyframeBuffer& buffer, FactorGraph& graph, const GraphUpdateOptions& options);

}  // namespace fslam::slam
