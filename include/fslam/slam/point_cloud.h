// The dense map of a SLAM run: keyframe pixels back-projected to the world where at least `min_views` neighbouring
// keyframes agree with their depth (DROID-SLAM's visualisation filter, with a relative threshold).
//
// For keyframe i and each neighbour j ∈ {i−k, …, i−1, i+1, …, i+k} (k = `neighbors`, within [0, N)), every grid pixel
// u of i with inverse depth d_i is moved into j: X = T_j·T_i⁻¹·π⁻¹(u, d_i) (homogeneous), u_j = π(X), and its inverse
// depth in j is d_proj = X_w / X_z. Neighbour j agrees when the projection is valid (X_z > kMinDepth and u_j inside
// j's grid, DESIGN.md §3) and |D_j(u_j) − d_proj| ≤ relative_threshold · d_proj, D_j sampled bilinearly. A pixel is
// kept when at least `min_views` neighbours agree, its inverse depth is finite, > 0 and above
// min_disp_ratio · mean(d_i) (DROID-SLAM drops pixels below 0.5 of the keyframe's mean: the far, unreliable ones).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

namespace fslam::slam {

struct PointCloudOptions {
  int64_t neighbors = 2;             // k temporal neighbours on each side; ≥ 1
  int64_t min_views = 2;             // agreeing neighbours needed; ≥ 1
  double relative_threshold = 0.05;  // on inverse depth; > 0
  double min_disp_ratio = 0.5;       // ≥ 0
  void check() const;
};

struct PointCloud {
  at::Tensor points;    // [P, 3] float32 world coordinates
  at::Tensor colors;    // [P, 3] uint8 RGB
  at::Tensor keyframe;  // [P] int64 index of the keyframe each point comes from
  at::Tensor kept;      // [N, h, w] bool: the pixels that became points (points are in keyframe, then raster order)
};

// poses [N, 7] world→camera, disps [N, h, w] inverse depth on the grid, intrinsics [N, 4] on the grid,
// images [N, 3, H, W] uint8 RGB with H = s·h, W = s·w (s ≥ 1; each grid pixel takes the mean colour of its s×s
// block). Tensors on one device; outputs on that device.
PointCloud filtered_point_cloud(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                const at::Tensor& images, const PointCloudOptions& options = {});

}  // namespace fslam::slam
