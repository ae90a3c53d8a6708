// Choosing the edges of a keyframe graph (DROID-SLAM's add_proximity_factors): every slot i of [i_begin, size) gets
// band edges to the `radius` + 1 slots before it (both directions); then candidate pairs i ∈ [i_begin, size),
// j ∈ [j_begin, size) with |i − j| > radius are taken in order of increasing frame distance below `thresh`, both
// directions, each suppressing its neighbours within `nms` (also around edges already in the graph), while the edge
// budget allows: DROID-SLAM counts every band edge (also one already in the graph) and the chosen pairs' edges, and
// takes a pair while that count is ≤ max_edges, so the band edges all come and the result may pass the budget by
// the last pair's two edges.
#pragma once

#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "fslam/slam/factor_graph.h"
#include "fslam/slam/keyframe_buffer.h"
#include "fslam/slam/slam_options.h"

namespace fslam::slam {

// The new edges (i, j) not already in `graph` (max_edges −1: no budget). A candidate whose full motion (frame
// distance with β = 1) exceeds `reach` (FlowSource::reach) is none; band edges are always added.
std::vector<std::pair<int64_t, int64_t>> proximity_edges(const KeyframeBuffer& buffer, const FactorGraph& graph,
                                                         int64_t i_begin, int64_t j_begin,
                                                         const ProximityOptions& options, double beta,
                                                         int64_t max_edges,
                                                         double reach = std::numeric_limits<double>::infinity());

}  // namespace fslam::slam
