#include "fslam/slam/keyframe_buffer.h"

#include <ATen/ATen.h>

#include <cmath>

#include "fslam/util/check.h"

namespace fslam::slam {

KeyframeBuffer::KeyframeBuffer(int64_t capacity, int64_t grid_height, int64_t grid_width)
    : capacity_(capacity), height_(grid_height), width_(grid_width) {
  FSLAM_CHECK(capacity >= 1, "keyframe buffer capacity must be >= 1, got ", capacity);
  FSLAM_CHECK(grid_height >= 1 && grid_width >= 1, "keyframe buffer grid must be non-empty, got ", grid_height,
              "x", grid_width);
  const at::TensorOptions f32 = at::TensorOptions().dtype(at::kFloat);
  poses_ = at::zeros({capacity, 7}, f32);
  disps_ = at::zeros({capacity, grid_height, grid_width}, f32);
  intrinsics_ = at::zeros({capacity, 4}, f32);
  frame_indices_.reserve(capacity);
  timestamps_.reserve(capacity);
  colours_.reserve(capacity);
  encodings_.reserve(capacity);
}

int64_t KeyframeBuffer::append(KeyframeData keyframe) {
  FSLAM_CHECK(!full(), "keyframe buffer full (", capacity_, " keyframes)");
  FSLAM_CHECK(keyframe.disp.sizes() == at::IntArrayRef({height_, width_}), "keyframe disp must be [", height_, ", ",
              width_, "], got ", keyframe.disp.sizes());
  const int64_t slot = size_++;
  poses_[slot].copy_(keyframe.pose);
  disps_[slot].copy_(keyframe.disp);
  intrinsics_[slot].copy_(keyframe.intrinsics);
  frame_indices_.push_back(keyframe.frame_index);
  timestamps_.push_back(keyframe.timestamp);
  colours_.push_back(std::move(keyframe.colour));
  encodings_.push_back(std::move(keyframe.encoding));
  return slot;
}

double KeyframeBuffer::normalize_scale() {
  if (size_ == 0) return 1.0;
  const double s = disps().mean().item<double>();
  if (!(s > 0) || !std::isfinite(s)) return 1.0;
  disps().div_(s);
  poses().narrow(1, 0, 3).mul_(s);
  return s;
}

void KeyframeBuffer::remove(int64_t slot) {
  FSLAM_CHECK(slot >= 0 && slot < size_, "keyframe slot ", slot, " out of range [0, ", size_, ")");
  if (slot + 1 < size_) {
    const int64_t tail = size_ - slot - 1;
    poses_.narrow(0, slot, tail).copy_(poses_.narrow(0, slot + 1, tail).clone());
    disps_.narrow(0, slot, tail).copy_(disps_.narrow(0, slot + 1, tail).clone());
    intrinsics_.narrow(0, slot, tail).copy_(intrinsics_.narrow(0, slot + 1, tail).clone());
  }
  frame_indices_.erase(frame_indices_.begin() + slot);
  timestamps_.erase(timestamps_.begin() + slot);
  colours_.erase(colours_.begin() + slot);
  encodings_.erase(encodings_.begin() + slot);
  --size_;
}

at::Tensor KeyframeBuffer::poses() const { return poses_.narrow(0, 0, size_); }
at::Tensor KeyframeBuffer::disps() const { return disps_.narrow(0, 0, size_); }
at::Tensor KeyframeBuffer::intrinsics() const { return intrinsics_.narrow(0, 0, size_); }

}  // namespace fslam::slam
