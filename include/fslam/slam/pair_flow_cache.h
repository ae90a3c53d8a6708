// The grid flow of ordered frame pairs, kept across graphs (the classical flow source: its flow of a pair depends on
// the two images only, which never change, so a pair is computed once).
//
// Keys are the frames' sequence indices (data::Frame::index), not keyframe slots: slots are renumbered when a
// keyframe goes, and the final filler encodes a frame again from the input under the same index. At most `capacity`
// pairs are kept; the least recently used goes first, so the memory is bounded (16·h·w bytes per pair: target and
// weight, [h, w, 2] float32 each; 24·h·w once its filled flow is asked for).
#pragma once

#include <cstdint>
#include <list>
#include <map>
#include <utility>

#include "fslam/slam/classical_pair_flow.h"

namespace fslam::slam {

class PairFlowCache {
 public:
  explicit PairFlowCache(int64_t capacity);  // ≥ 1, else fslam::Error
  // The pair's flow, marked as just used; nullptr when it is not kept.
  const GridFlow* find(int64_t i, int64_t j);
  // The pair's filled_grid_flow, computed on the first request and kept with the pair (the motion filter's and the
  // guess chains' starting flows ask for the same pairs again and again); nullptr when the pair is not kept.
  const at::Tensor* find_filled(int64_t i, int64_t j);
  // Keeps (or replaces) the pair's flow, dropping the least recently used pair beyond the capacity.
  void insert(int64_t i, int64_t j, GridFlow flow);
  int64_t size() const { return static_cast<int64_t>(entries_.size()); }
  int64_t capacity() const { return capacity_; }

 private:
  using Key = std::pair<int64_t, int64_t>;
  int64_t capacity_;
  std::list<Key> recency_;  // most recent first
  struct Entry {
    GridFlow flow;
    std::list<Key>::iterator position;
    at::Tensor filled;  // undefined until find_filled
  };
  std::map<Key, Entry> entries_;
  // The pair's entry, marked as just used; nullptr when it is not kept.
  Entry* touch(int64_t i, int64_t j);
};

}  // namespace fslam::slam
