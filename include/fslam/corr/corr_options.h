// Options of the correlation layer (DESIGN.md §4 corr/, §5: radius 3, 4 levels).
#pragma once

#include <cstdint>

namespace fslam::corr {

// How the dot products of the two feature maps are scaled.
enum class CorrScale {
  kDroid,       // both maps divided by 4 (a factor 1/16 on the product), as DROID-SLAM
  kInvSqrtDim,  // 1/sqrt(C), C = feature channels
};

struct CorrOptions {
  int64_t radius = 3;  // window half-size r: (2r+1)² samples per level; ≥ 0
  int64_t levels = 4;  // pyramid levels (level l: the second map average-pooled by 2^l); ≥ 1
  CorrScale scale = CorrScale::kDroid;

  // Throws fslam::Error naming the field when a value is out of range.
  void check() const;
  // The factor on <f1, f2> for C channels.
  double factor(int64_t channels) const;
  // Channels of one level, (2r+1)², and of the whole lookup, levels·(2r+1)².
  int64_t channels_per_level() const { return (2 * radius + 1) * (2 * radius + 1); }
  int64_t channels() const { return levels * channels_per_level(); }
};

}  // namespace fslam::corr
