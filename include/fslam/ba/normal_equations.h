// Normal equations of one Gauss–Newton step and their Schur complement on the depths (docs/bi_ba.md).
//
// Unknowns: x = the tangent updates of the P = N − fixed_poses variable poses ([P, 6]) and z = the inverse-depth
// updates of every frame's grid pixels ([N, h·w]). With J = ∂prediction and W the residual weights,
//   [ H   E ] [x]   [v]        H = Σ J_ξᵀ W J_ξ (6×6 blocks),  E = Σ J_ξᵀ W J_d (6 × h·w blocks per (pose, frame)),
//   [ Eᵀ  C ] [z] = [w]        C = Σ W J_d² + eta_factor·η + 1e-7 (diagonal, per pixel),  v = Σ J_ξᵀ W r, w = Σ J_d W r.
// The depth block is diagonal (each residual touches the depth of one pixel of frame ii[e]), so
//   S = H − E C⁻¹ Eᵀ,  g = v − E C⁻¹ w,  (S + diag(ep + lm·S_kk))·x = g,  z = C⁻¹ (w − Eᵀ x).
// S is stored as a list of 6×6 blocks (SystemLayout::s_blocks): the H blocks of the edges plus the fill-in of the
// Schur complement (pairs of E blocks that share a frame). Both implementations produce the same ReducedSystem.
//
// A geometry row of edge (i, j) depends on d_i(u) and, through its sample s = Σ_k b_k·D_j(c_k), on four depths
// of frame j (∂prediction/∂D_j(c_k) = b_k·J_s). The exact depth block would couple d_i with those; the system keeps
// the gradient exact (w and E also get the corners' terms b_k·J_s·W·r and b_k·J_ξᵀ·W·J_s) and uses the diagonal of
// the depth block instead (C also gets b_k·W·J_s² at each corner c_k: the corners' mutual terms bounded by
// (Σ_k b_k·δ_k)² ≤ Σ_k b_k·δ_k²). A fixed point of the iteration is then a stationary point of the objective
// (docs/bi_ba.md "Linearisation of the geometry term").
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <utility>
#include <vector>

#include "fslam/ba/options.h"
#include "fslam/ba/residuals.h"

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
};

// `geometry`: the E blocks of the geometry rows' frame-j terms are part of the system (for a symmetric graph they
// coincide with those of the reverse edges). `motion_only`: no E blocks at all (the depths are constants), so
// S = H and g = v (BaOptions::motion_only).
SystemLayout make_layout(const at::Tensor& ii, const at::Tensor& jj, int64_t num_frames, int64_t fixed_poses,
                         bool geometry, bool motion_only = false);

// The reduced camera system (before LM damping) and what back-substitution needs.
struct ReducedSystem {
  at::Tensor s_blocks;  // [B, S, 6, 6] blocks of S in SystemLayout::s_blocks order
  at::Tensor rhs;       // [B, P, 6] g
  at::Tensor e_blocks;  // [B, K, 6, h·w] E blocks in SystemLayout::e_blocks order
  at::Tensor inv_c;     // [B, N, h·w] C⁻¹
  at::Tensor w_disp;    // [B, N, h·w] w
};

// eta: [B, N, h, w] or undefined (0). ATen ops, differentiable; the dtype of the linearisation.
ReducedSystem assemble_torch(const Linearization& lin, const at::Tensor& eta, const SystemLayout& layout,
                             const BaOptions& options);
// Our CPU kernel: same blocks, float64 (fixed-order reductions, bit-identical across thread counts). No autograd.
ReducedSystem assemble_fused(const Linearization& lin, const at::Tensor& eta, const SystemLayout& layout,
                             const BaOptions& options);

// S (with LM damping) as a dense [B, 6P, 6P] matrix, in the dtype of the blocks.
at::Tensor dense_reduced_matrix(const ReducedSystem& system, const SystemLayout& layout, const BaOptions& options);

// The solution of one step: pose updates [B, P, 6], depth updates [B, N, h·w] (both zero for a batch element whose
// factorisation failed, flagged in `failed` [B] bool).
struct StepSolution {
  at::Tensor dx;
  at::Tensor dz;
  at::Tensor failed;
};
// Dense Cholesky in float64 (differentiable).
StepSolution solve_dense(const ReducedSystem& system, const SystemLayout& layout, const BaOptions& options);
// Eigen's sparse Cholesky (SimplicialLLT, float64) per batch element; CPU tensors, no autograd.
StepSolution solve_sparse(const ReducedSystem& system, const SystemLayout& layout, const BaOptions& options);

}  // namespace fslam::ba
