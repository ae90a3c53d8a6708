// The edges between keyframe slots that an update iterates over (DROID-SLAM's factor graph).
//
// An edge (i, j) carries flow on the pixels of slot i into slot j, its age (updates since it was added) and the flow
// source's per-edge state. Edges are unique and never i == j (monocular).
//
// Inactive edges (DROID-SLAM factor_graph.py: ii_inac, target_inac, weight_inac): an active edge removed with
// `store` keeps its last target and confidence; later updates may add them to the BA (GraphUpdate::inactive_*),
// and an edge (i, j) that is inactive is never added again with a fresh state (__filter_repeated_edges).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "fslam/slam/flow_source.h"

namespace fslam::slam {

struct GraphEdge {
  int64_t i = 0, j = 0;
  int64_t age = 0;
  EdgeFlowState state;
};

struct InactiveEdge {
  int64_t i = 0, j = 0;
  at::Tensor target, weight;  // [h, w, 2] the last update's
};

class FactorGraph {
 public:
  const std::vector<GraphEdge>& edges() const { return edges_; }
  std::vector<GraphEdge>& edges() { return edges_; }
  int64_t size() const { return static_cast<int64_t>(edges_.size()); }
  bool empty() const { return edges_.empty(); }
  // Whether (i, j) is an active or an inactive edge.
  bool contains(int64_t i, int64_t j) const;

  // Adds (i, j) unless i == j or it is present (active or inactive); returns whether it was added.
  bool add(int64_t i, int64_t j);
  // Removes the active edges `predicate` selects; with `store`, those that carry a target and a confidence become
  // inactive edges (DROID-SLAM rm_factors(mask, store=True)).
  void remove_if(const std::function<bool(const GraphEdge&)>& predicate, bool store = false);
  // Keeps at most `max_edges` active edges, removing the oldest first (stored as inactive edges, as DROID-SLAM's
  // max_factors rule).
  void keep_youngest(int64_t max_edges);
  // Removes the active and inactive edges touching `slot` and renumbers the slots after it (KeyframeBuffer::remove).
  void remove_slot(int64_t slot);
  void age_all();
  void clear() {
    edges_.clear();
    inactive_.clear();
  }

  const std::vector<InactiveEdge>& inactive() const { return inactive_; }

  at::Tensor ii() const;  // [E] int64
  at::Tensor jj() const;
  int64_t min_i() const;     // smallest i (the graph must not be empty)
  int64_t min_slot() const;  // smallest i or j

 private:
  std::vector<GraphEdge> edges_;
  std::vector<InactiveEdge> inactive_;
};

}  // namespace fslam::slam
