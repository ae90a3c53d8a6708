// The keyframes of a SLAM run: fixed capacity (SlamOptions::buffer), one slot per keyframe in time order.
//
// Geometry is stored in preallocated tensors (float32, CPU): poses [capacity, 7] world→camera, inverse depths
// [capacity, h, w], grid intrinsics [capacity, 4]; per slot also the frame index and timestamp, a grid-resolution
// colour image [3, h, w] uint8 (point colours), and the flow source's encoding. Removing a slot shifts the later
// ones down, so slots stay contiguous and in time order.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

#include "fslam/slam/flow_source.h"

namespace fslam::slam {

struct KeyframeData {
  int64_t frame_index = 0;
  double timestamp = 0;
  at::Tensor pose;        // [7] world→camera
  at::Tensor disp;        // [h, w]
  at::Tensor intrinsics;  // [4] grid
  at::Tensor colour;      // [3, h, w] uint8
  FrameEncoding encoding;
};

class KeyframeBuffer {
 public:
  KeyframeBuffer(int64_t capacity, int64_t grid_height, int64_t grid_width);

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  bool full() const { return size_ == capacity_; }
  int64_t grid_height() const { return height_; }
  int64_t grid_width() const { return width_; }

  // Appends a keyframe and returns its slot; throws fslam::Error when full (check full() first).
  int64_t append(KeyframeData keyframe);
  // Rescales the map so that the mean inverse depth of the keyframes is 1: inverse depths / s, translations · s
  // with s the mean before (DROID-SLAM depth_video.py normalize, run before every global BA of a monocular map;
  // a change of gauge: every induced flow stays the same). Returns s; 1 for an empty buffer or zero depths.
  double normalize_scale();
  // Removes slot `slot`, shifting the later slots down by one.
  void remove(int64_t slot);

  // Views of the first size() slots (writes go to the buffer).
  at::Tensor poses() const;       // [size, 7]
  at::Tensor disps() const;       // [size, h, w]
  at::Tensor intrinsics() const;  // [size, 4]
  int64_t frame_index(int64_t slot) const { return frame_indices_.at(slot); }
  double timestamp(int64_t slot) const { return timestamps_.at(slot); }
  const at::Tensor& colour(int64_t slot) const { return colours_.at(slot); }
  const FrameEncoding& encoding(int64_t slot) const { return encodings_.at(slot); }

 private:
  int64_t capacity_, height_, width_;
  int64_t size_ = 0;
  at::Tensor poses_, disps_, intrinsics_;
  std::vector<int64_t> frame_indices_;
  std::vector<double> timestamps_;
  std::vector<at::Tensor> colours_;
  std::vector<FrameEncoding> encodings_;
};

}  // namespace fslam::slam
