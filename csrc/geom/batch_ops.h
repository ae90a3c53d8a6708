// Internal helpers of geom/: batch broadcasting and the cross product over the last dimension.
#pragma once

#include <ATen/ATen.h>

#include <utility>

#include "fslam/util/check.h"

namespace fslam::geom::detail {

// Expands a [..., m] and b [..., n] to a common batch shape (all but the last dimension).
inline std::pair<at::Tensor, at::Tensor> broadcast_batch(const at::Tensor& a, const at::Tensor& b) {
  FSLAM_CHECK(a.dim() >= 1 && b.dim() >= 1, "tensors need a last dimension");
  std::vector<int64_t> batch = at::infer_size(a.sizes().slice(0, a.dim() - 1), b.sizes().slice(0, b.dim() - 1));
  std::vector<int64_t> a_shape = batch, b_shape = batch;
  a_shape.push_back(a.size(-1));
  b_shape.push_back(b.size(-1));
  return {a.expand(a_shape), b.expand(b_shape)};
}

// a × b over the last dimension (size 3); batch dimensions broadcast.
inline at::Tensor cross3(const at::Tensor& a, const at::Tensor& b) {
  return at::linalg_cross(a, b, -1);
}

}  // namespace fslam::geom::detail
