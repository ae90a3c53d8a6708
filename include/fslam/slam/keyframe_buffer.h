// The keyframes of a SLAM run: fixed capacity (SlamOptions::buffer), one slot per keyframe in time order.
//
// Everything per slot lives in tensors preallocated on the run's device (as DROID-SLAM's depth_video.py
// DepthVideo): poses [capacity, 7] float32 world→camera, inverse depths [capacity, h, w] float32, grid intrinsics
// [capacity, 4] float32 and grid-resolution colours [capacity, 3, h, w] uint8 at construction; the flow source's
// encoding at the first append, one [capacity, ...] tensor per entry in that entry's dtype and device (later
// keyframes must match it). Appending a keyframe copies into its slot and allocates nothing; the host keeps only the
// frame index and timestamp. Removing a slot shifts the later ones down, so slots stay contiguous and in time order.
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <cstdint>
#include <vector>

#include "fslam/slam/flow_source.h"

namespace fslam::slam {

// A keyframe to append: its tensors on any device (copied into the buffer's slot).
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
  KeyframeBuffer(int64_t capacity, int64_t grid_height, int64_t grid_width,
                 const c10::Device& device = c10::Device(c10::kCPU));

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  bool full() const { return size_ == capacity_; }
  int64_t grid_height() const { return height_; }
  int64_t grid_width() const { return width_; }
  c10::Device device() const { return poses_.device(); }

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
  at::Tensor colours() const;     // [size, 3, h, w] uint8
  int64_t frame_index(int64_t slot) const { return frame_indices_.at(slot); }
  double timestamp(int64_t slot) const { return timestamps_.at(slot); }
  at::Tensor colour(int64_t slot) const;  // [3, h, w] uint8 (a view)
  // Views of the slot's encoding; the reference stays valid (and its views point at whatever keyframe the slot
  // holds) for the buffer's lifetime.
  const FrameEncoding& encoding(int64_t slot) const;

 private:
  int64_t capacity_, height_, width_;
  int64_t size_ = 0;
  // The encoding's storage, one [capacity, ...] tensor per entry (undefined where the first keyframe's entry was),
  // and every slot's views of it; allocated by the first append.
  void allocate_encodings(const FrameEncoding& first);

  at::Tensor poses_, disps_, intrinsics_, colours_;
  std::vector<int64_t> frame_indices_;
  std::vector<double> timestamps_;
  FrameEncoding encoding_storage_;
  std::vector<FrameEncoding> slot_encodings_;
};

}  // namespace fslam::slam
