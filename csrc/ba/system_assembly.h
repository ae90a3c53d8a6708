// Normal equations of one Gauss–Newton step and their Schur complement on the depths (docs/bi_ba.md).
//
// Unknowns: x = the tangent updates of the P = N − fixed_poses variable poses ([P, 6]) and z = the inverse-depth
// updates of every frame's grid pixels ([N, h·w]). With J = ∂prediction and W the residual weights,
//   [ H   E ] [x]   [v]        H = Σ J_ξᵀ W J_ξ (6×6 blocks),  E = Σ J_ξᵀ W J_d (6 × h·w blocks per (pose, frame)),
//   [ Eᵀ  C ] [z] = [w]        C = Σ W J_d² + eta_factor·η + 1e-7 (diagonal, per pixel),  v = Σ J_ξᵀ W r, w = Σ J_d W
//   r.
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
//
// The block layout: system_layout.h; the per-edge terms and their reduction: edge_terms.h; the solves: step_solve.h.
#pragma once

#include <ATen/core/Tensor.h>

#include "fslam/ba/options.h"
#include "residuals.h"
#include "system_layout.h"

namespace fslam::ba {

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
// The fused kernels' per-edge terms summed into the same blocks (ba_dispatch.cpp picks the device's way): on the
// CPU our fixed-order float64 reduction (bit-identical across thread counts), on a GPU ATen's (reduce_edge_terms).
// No autograd.
ReducedSystem assemble_fused(const Linearization& lin, const at::Tensor& eta, const SystemLayout& layout,
                             const BaOptions& options);

}  // namespace fslam::ba
