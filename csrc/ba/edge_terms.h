// The per-edge terms of the normal equations (system_assembly.h) before they are summed into the reduced camera
// system: computed by ATen ops (the torch implementation) or by our kernels (the fused implementation, CPU or CUDA:
// edge_terms_fused), then summed by ATen ops (reduce_edge_terms) or, for the fused implementation on the CPU, by
// its fixed-order float64 reduction (reduce_edge_terms_cpu, fused_cpu.cpp).
#pragma once

#include <ATen/core/Tensor.h>

#include "fslam/ba/options.h"
#include "fused_pixel.h"
#include "residuals.h"
#include "system_assembly.h"
#include "system_layout.h"

namespace fslam::ba {

struct EdgeTerms {
  at::Tensor h_ii, h_ij, h_jj;  // [B, E, 6, 6]  Σ J_ξiᵀWJ_ξi, Σ J_ξiᵀWJ_ξj, Σ J_ξjᵀWJ_ξj over the edge's rows
  at::Tensor v_i, v_j;          // [B, E, 6]     Σ J_ξᵀWr
  at::Tensor e_i, e_j;          // [B, E, 6, hw] Σ_rows J_ξᵀWJ_d per pixel of frame ii[e]
  at::Tensor c, w;              // [B, E, hw]    Σ_rows WJ_d², Σ_rows J_dWr
  // The geometry rows at their sample s in frame jj[e], before the bilinear corner weights (undefined without
  // geometry): J_ξᵀWJ_s [B, E, hw, 6], WJ_s² and J_sWr [B, E, hw].
  at::Tensor e_sample_i, e_sample_j;
  at::Tensor c_sample, w_sample;
};

// ATen ops, differentiable.
EdgeTerms edge_terms_torch(const Linearization& lin);

// The same terms as our kernels write them (float64, contiguous): h [B, E, 3, 6, 6] (ii, ij, jj), v [B, E, 2, 6],
// e [B, E, 2, 6, hw], c and w [B, E, hw]; with geometry e_sample [B, E, 2, hw, 6], c_sample and w_sample
// [B, E, hw] (undefined without).
struct PackedEdgeTerms {
  at::Tensor h, v, e, c, w;
  at::Tensor e_sample, c_sample, w_sample;
  EdgeTerms unpack() const;  // views
  // Uninitialised terms of `edges` edges per batch element; e_sample, c_sample, w_sample only with geometry.
  static PackedEdgeTerms empty(int64_t batch, int64_t edges, int64_t hw, bool geometry, const at::Device& device);
  // The per-pixel outputs' pointers (PixelTermData's input pointers null, for the caller to set).
  template <typename T>
  fused::PixelTermData<T> outputs() const {
    fused::PixelTermData<T> data{};
    data.e_blocks = e.data_ptr<double>();
    data.c = c.data_ptr<double>();
    data.w = w.data_ptr<double>();
    if (e_sample.defined()) {
      data.e_sample = e_sample.data_ptr<double>();
      data.c_sample = c_sample.data_ptr<double>();
      data.w_sample = w_sample.data_ptr<double>();
    }
    return data;
  }
};

// Our kernel (fused_pixel.h) on the linearisation's device: CPU (at::parallel_for over edges) or CUDA.
PackedEdgeTerms edge_terms_fused(const Linearization& lin);

// Sums the terms into S, g, E, C⁻¹ and w (index_add on the terms' device and dtype; corner_index / corner_weight
// are the linearisation's).
ReducedSystem reduce_edge_terms(const EdgeTerms& terms, const at::Tensor& corner_index, const at::Tensor& corner_weight,
                                const at::Tensor& eta, const SystemLayout& layout, const BaOptions& options);

}  // namespace fslam::ba
