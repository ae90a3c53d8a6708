#include "fslam/slam/factor_graph.h"

#include <ATen/ATen.h>

#include <algorithm>

#include "fslam/util/check.h"

namespace fslam::slam {

bool FactorGraph::contains(int64_t i, int64_t j) const {
  return std::any_of(edges_.begin(), edges_.end(), [&](const GraphEdge& e) { return e.i == i && e.j == j; }) ||
         std::any_of(inactive_.begin(), inactive_.end(), [&](const InactiveEdge& e) { return e.i == i && e.j == j; });
}

bool FactorGraph::add(int64_t i, int64_t j) {
  if (i == j || contains(i, j)) return false;
  GraphEdge edge;
  edge.i = i;
  edge.j = j;
  edges_.push_back(std::move(edge));
  return true;
}

void FactorGraph::remove_if(const std::function<bool(const GraphEdge&)>& predicate, bool store) {
  std::vector<GraphEdge> kept;
  kept.reserve(edges_.size());
  for (GraphEdge& e : edges_) {
    if (!predicate(e)) {
      kept.push_back(std::move(e));
    } else if (store && e.state.target.defined() && e.state.weight.defined()) {
      inactive_.push_back({e.i, e.j, e.state.target, e.state.weight});
    }
  }
  edges_ = std::move(kept);
}

void FactorGraph::keep_youngest(int64_t max_edges) {
  if (size() <= max_edges) return;
  std::stable_sort(edges_.begin(), edges_.end(), [](const GraphEdge& a, const GraphEdge& b) { return a.age < b.age; });
  for (size_t k = static_cast<size_t>(max_edges); k < edges_.size(); ++k) {
    const GraphEdge& e = edges_[k];
    if (e.state.target.defined() && e.state.weight.defined()) {
      inactive_.push_back({e.i, e.j, e.state.target, e.state.weight});
    }
  }
  edges_.resize(max_edges);
}

void FactorGraph::remove_slot(int64_t slot) {
  remove_if([slot](const GraphEdge& e) { return e.i == slot || e.j == slot; });
  inactive_.erase(std::remove_if(inactive_.begin(), inactive_.end(),
                                 [slot](const InactiveEdge& e) { return e.i == slot || e.j == slot; }),
                  inactive_.end());
  auto renumber = [slot](int64_t& s) {
    if (s > slot) --s;
  };
  for (GraphEdge& e : edges_) {
    renumber(e.i);
    renumber(e.j);
  }
  for (InactiveEdge& e : inactive_) {
    renumber(e.i);
    renumber(e.j);
  }
}

void FactorGraph::age_all() {
  for (GraphEdge& e : edges_) ++e.age;
}

at::Tensor FactorGraph::ii() const {
  std::vector<int64_t> values;
  values.reserve(edges_.size());
  for (const GraphEdge& e : edges_) values.push_back(e.i);
  return at::tensor(values, at::kLong);
}

at::Tensor FactorGraph::jj() const {
  std::vector<int64_t> values;
  values.reserve(edges_.size());
  for (const GraphEdge& e : edges_) values.push_back(e.j);
  return at::tensor(values, at::kLong);
}

int64_t FactorGraph::min_i() const {
  FSLAM_CHECK(!edges_.empty(), "FactorGraph::min_i: the graph has no edges");
  int64_t m = edges_.front().i;
  for (const GraphEdge& e : edges_) m = std::min(m, e.i);
  return m;
}

int64_t FactorGraph::min_slot() const {
  FSLAM_CHECK(!edges_.empty(), "FactorGraph::min_slot: the graph has no edges");
  int64_t m = edges_.front().i;
  for (const GraphEdge& e : edges_) m = std::min({m, e.i, e.j});
  return m;
}

}  // namespace fslam::slam
