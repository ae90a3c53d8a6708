// PLY point clouds from tensors: the core's [P, 3] points and [P, 3] uint8 colours written through the foundation
// layer's PLY writer (base/ply.h, which also reads them back).
#pragma once

#include <ATen/core/Tensor.h>

#include <filesystem>

#include "fslam/base/ply.h"

namespace fslam::io {

using base::PlyEncoding;

// points [P, 3] (any floating dtype and device; written as float32), colors [P, 3] uint8 RGB or an undefined tensor
// for a cloud without colour. Written atomically. Throws fslam::Error for wrong shapes or dtypes, non-finite
// coordinates (naming the first bad vertex) or an unwritable path.
void write_ply(const std::filesystem::path& path, const at::Tensor& points, const at::Tensor& colors = {},
               PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian);

}  // namespace fslam::io
