#include "fslam/slam/pair_flow_cache.h"

#include "fslam/util/check.h"

namespace fslam::slam {

PairFlowCache::PairFlowCache(int64_t capacity) : capacity_(capacity) {
  FSLAM_CHECK(capacity >= 1, "the pair flow cache needs a capacity >= 1, got ", capacity);
}

PairFlowCache::Entry* PairFlowCache::touch(int64_t i, int64_t j) {
  const auto found = entries_.find({i, j});
  if (found == entries_.end()) return nullptr;
  recency_.splice(recency_.begin(), recency_, found->second.position);
  return &found->second;
}

const GridFlow* PairFlowCache::find(int64_t i, int64_t j) {
  Entry* entry = touch(i, j);
  return entry != nullptr ? &entry->flow : nullptr;
}

const at::Tensor* PairFlowCache::find_filled(int64_t i, int64_t j) {
  Entry* entry = touch(i, j);
  if (entry == nullptr) return nullptr;
  if (!entry->filled.defined()) entry->filled = filled_grid_flow(entry->flow);
  return &entry->filled;
}

void PairFlowCache::insert(int64_t i, int64_t j, GridFlow flow) {
  const Key key{i, j};
  const auto found = entries_.find(key);
  if (found != entries_.end()) {
    found->second.flow = std::move(flow);
    found->second.filled = at::Tensor();
    recency_.splice(recency_.begin(), recency_, found->second.position);
    return;
  }
  recency_.push_front(key);
  entries_.emplace(key, Entry{std::move(flow), recency_.begin(), at::Tensor()});
  while (static_cast<int64_t>(entries_.size()) > capacity_) {
    entries_.erase(recency_.back());
    recency_.pop_back();
  }
}

}  // namespace fslam::slam
