// The block layout of the normal equations of one graph: which 6×6 blocks of the reduced camera system S and which
// E blocks exist, and where each edge's terms go (the system itself: system_assembly.h; docs/bi_ba.md).
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <cstdint>
#include <utility>
#include <vector>

namespace fslam::ba {

// The block structure of one graph, built on the CPU from ii, jj (deterministic order).
struct SystemLayout {
  int64_t num_frames = 0;
  int64_t fixed_poses = 0;
  int64_t num_poses = 0;  // variable poses P = max(N − fixed_poses, 0); variable k is frame k + fixed_poses
  // Blocks of S as (row pose, column pose), sorted; both (k, l) and (l, k) are present.
  std::vector<std::pair<int64_t, int64_t>> s_blocks;
  // E blocks as (pose, frame), sorted.
  std::vector<std::pair<int64_t, int64_t>> e_blocks;
  // Per edge: the S blocks its H_ii, H_ij, H_ji, H_jj contribute to, its v_i / v_j poses, and its E_i / E_j
  // blocks (−1 where a pose is fixed).
  std::vector<int64_t> edge_s_ii, edge_s_ij, edge_s_ji, edge_s_jj;
  std::vector<int64_t> edge_pose_i, edge_pose_j;
  std::vector<int64_t> edge_e_i, edge_e_j;
  // Per edge: its source frame ii[e] (whose depths it touches).
  std::vector<int64_t> edge_frame_i;
  // Per edge, with the geometry term: its target frame jj[e] (whose depths its geometry rows sample) and the E
  // blocks (pose i, frame j), (pose j, frame j) of those rows (−1 where a pose is fixed or without geometry).
  std::vector<int64_t> edge_frame_j;
  std::vector<int64_t> edge_e_sample_i, edge_e_sample_j;
  // Schur pairs: E blocks a, b sharing a frame contribute −E_a·C⁻¹·E_bᵀ to S block pair_s (all ordered pairs).
  std::vector<int64_t> pair_a, pair_b, pair_s;
  // The pair (b, a) of each pair (a, b): its fill is the transpose.
  std::vector<int64_t> pair_mirror;
};

// `geometry`: the E blocks of the geometry rows' frame-j terms are part of the system (for a symmetric graph they
// coincide with those of the reverse edges). `motion_only`: no E blocks at all (the depths are constants), so
// S = H and g = v (BaOptions::motion_only).
SystemLayout make_layout(const at::Tensor& ii, const at::Tensor& jj, int64_t num_frames, int64_t fixed_poses,
                         bool geometry, bool motion_only = false);

// Helpers of the assembly and the solves: `values` as an int64 tensor on `device`; the first (pose) or second
// members of a list of blocks.
at::Tensor long_tensor(const std::vector<int64_t>& values, const at::Device& device);
std::vector<int64_t> block_rows(const std::vector<std::pair<int64_t, int64_t>>& blocks, bool first);

}  // namespace fslam::ba
