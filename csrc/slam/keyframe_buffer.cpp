#include "fslam/slam/keyframe_buffer.h"

#include <ATen/ATen.h>

#include <cmath>

#include "fslam/slam/host_sync.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

// Moves slots [slot + 1, size) of `storage` down by one (the source range is copied first: the ranges overlap).
void shift_down(const at::Tensor& storage, int64_t slot, int64_t size) {
  const int64_t tail = size - slot - 1;
  if (tail > 0) storage.narrow(0, slot, tail).copy_(storage.narrow(0, slot + 1, tail).clone());
}

}  // namespace

KeyframeBuffer::KeyframeBuffer(int64_t capacity, int64_t grid_height, int64_t grid_width, const c10::Device& device)
    : capacity_(capacity), height_(grid_height), width_(grid_width) {
  FSLAM_CHECK(capacity >= 1, "keyframe buffer capacity must be >= 1, got ", capacity);
  FSLAM_CHECK(grid_height >= 1 && grid_width >= 1, "keyframe buffer grid must be non-empty, got ", grid_height, "x",
              grid_width);
  const at::TensorOptions f32 = at::TensorOptions().dtype(at::kFloat).device(device);
  poses_ = at::zeros({capacity, 7}, f32);
  disps_ = at::zeros({capacity, grid_height, grid_width}, f32);
  intrinsics_ = at::zeros({capacity, 4}, f32);
  colours_ = at::zeros({capacity, 3, grid_height, grid_width}, f32.dtype(at::kByte));
  frame_indices_.reserve(capacity);
  timestamps_.reserve(capacity);
}

void KeyframeBuffer::allocate_encodings(const FrameEncoding& first) {
  encoding_storage_.clear();
  for (const at::Tensor& entry : first) {
    std::vector<int64_t> shape{capacity_};
    if (entry.defined()) shape.insert(shape.end(), entry.sizes().begin(), entry.sizes().end());
    // Uninitialised: only slots below size() are ever read, and each was written by its append.
    encoding_storage_.push_back(entry.defined() ? at::empty(shape, entry.options()) : at::Tensor());
  }
  slot_encodings_.assign(capacity_, FrameEncoding(first.size()));
  for (int64_t slot = 0; slot < capacity_; ++slot) {
    for (size_t k = 0; k < first.size(); ++k) {
      if (encoding_storage_[k].defined()) slot_encodings_[slot][k] = encoding_storage_[k][slot];
    }
  }
}

int64_t KeyframeBuffer::append(KeyframeData keyframe) {
  FSLAM_CHECK(!full(), "keyframe buffer full (", capacity_, " keyframes)");
  FSLAM_CHECK(keyframe.disp.sizes() == at::IntArrayRef({height_, width_}), "keyframe disp must be [", height_, ", ",
              width_, "], got ", keyframe.disp.sizes());
  if (slot_encodings_.empty()) allocate_encodings(keyframe.encoding);
  FSLAM_CHECK(keyframe.encoding.size() == encoding_storage_.size(), "keyframe encoding has ", keyframe.encoding.size(),
              " entries, the buffer's first keyframe had ", encoding_storage_.size());
  for (size_t k = 0; k < encoding_storage_.size(); ++k) {
    const at::Tensor& entry = keyframe.encoding[k];
    const at::Tensor& storage = encoding_storage_[k];
    FSLAM_CHECK(entry.defined() == storage.defined() &&
                    (!entry.defined() ||
                     (entry.sizes() == storage.sizes().slice(1) && entry.scalar_type() == storage.scalar_type())),
                "keyframe encoding entry ", k, " does not match the buffer's first keyframe (",
                entry.defined() ? entry.sizes() : at::IntArrayRef{}, " vs ",
                storage.defined() ? storage.sizes().slice(1) : at::IntArrayRef{}, ")");
  }
  const int64_t slot = size_++;
  poses_[slot].copy_(keyframe.pose);
  disps_[slot].copy_(keyframe.disp);
  intrinsics_[slot].copy_(keyframe.intrinsics);
  colours_[slot].copy_(keyframe.colour);
  for (size_t k = 0; k < encoding_storage_.size(); ++k) {
    if (encoding_storage_[k].defined()) encoding_storage_[k][slot].copy_(keyframe.encoding[k]);
  }
  frame_indices_.push_back(keyframe.frame_index);
  timestamps_.push_back(keyframe.timestamp);
  return slot;
}

double KeyframeBuffer::normalize_scale() {
  if (size_ == 0) return 1.0;
  const double s = read_double(disps().mean());
  if (!(s > 0) || !std::isfinite(s)) return 1.0;
  disps().div_(s);
  poses().narrow(1, 0, 3).mul_(s);
  return s;
}

void KeyframeBuffer::remove(int64_t slot) {
  FSLAM_CHECK(slot >= 0 && slot < size_, "keyframe slot ", slot, " out of range [0, ", size_, ")");
  for (const at::Tensor& storage : {poses_, disps_, intrinsics_, colours_}) shift_down(storage, slot, size_);
  for (const at::Tensor& storage : encoding_storage_) {
    if (storage.defined()) shift_down(storage, slot, size_);
  }
  frame_indices_.erase(frame_indices_.begin() + slot);
  timestamps_.erase(timestamps_.begin() + slot);
  --size_;
}

at::Tensor KeyframeBuffer::poses() const {
  return poses_.narrow(0, 0, size_);
}
at::Tensor KeyframeBuffer::disps() const {
  return disps_.narrow(0, 0, size_);
}
at::Tensor KeyframeBuffer::intrinsics() const {
  return intrinsics_.narrow(0, 0, size_);
}
at::Tensor KeyframeBuffer::colours() const {
  return colours_.narrow(0, 0, size_);
}

at::Tensor KeyframeBuffer::colour(int64_t slot) const {
  FSLAM_CHECK(slot >= 0 && slot < size_, "keyframe slot ", slot, " out of range [0, ", size_, ")");
  return colours_[slot];
}

const FrameEncoding& KeyframeBuffer::encoding(int64_t slot) const {
  FSLAM_CHECK(slot >= 0 && slot < size_, "keyframe slot ", slot, " out of range [0, ", size_, ")");
  return slot_encodings_[slot];
}

}  // namespace fslam::slam
