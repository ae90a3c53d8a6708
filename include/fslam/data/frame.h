// One image of a sequence as the SLAM system and the evaluation see it (DESIGN.md §3).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <optional>
#include <string>

namespace fslam::data {

struct Frame {
  int64_t index = 0;         // position in the sequence as read (after start and stride)
  int64_t source_index = 0;  // position in the dataset's own image list
  double timestamp = 0;      // seconds (EuRoC's nanosecond stamps · 1e-9; index / fps where a dataset has none)
  std::string image_path;    // the file it came from ("" for a video)

  at::Tensor image;       // [3, H, W] uint8 RGB at the working resolution (gray images replicated to 3 channels)
  at::Tensor intrinsics;  // [4] float64 fx, fy, cx, cy of `image` (pixel centres at integer coordinates)

  // Ground truth where the dataset has it: world→camera pose [7] float64 (tx, ty, tz, qx, qy, qz, qw), and
  // metric depth [H, W] float32 aligned with `image` (0 where invalid; NaN/Inf in the source become 0).
  std::optional<at::Tensor> cam_from_world;
  std::optional<at::Tensor> depth;

  int64_t height() const { return image.size(1); }
  int64_t width() const { return image.size(2); }
};

}  // namespace fslam::data
