#include "system_assembly.h"

#include <ATen/ATen.h>

#include <algorithm>

#include "edge_terms.h"
#include "system_layout.h"

namespace fslam::ba {
namespace {

// Rows of `values` (along dim 1) whose index is ≥ 0, index_added into `into` at those indices.
at::Tensor index_add_valid(const at::Tensor& into, const std::vector<int64_t>& index, const at::Tensor& values) {
  std::vector<int64_t> rows, targets;
  for (size_t e = 0; e < index.size(); ++e) {
    if (index[e] >= 0) {
      rows.push_back(static_cast<int64_t>(e));
      targets.push_back(index[e]);
    }
  }
  if (rows.empty()) return into;
  const at::Device device = values.device();
  return into.index_add(1, long_tensor(targets, device), values.index_select(1, long_tensor(rows, device)));
}

// Adds values [B, E, hw, 4, F] (per edge, pixel of frame ii[e] and bilinear corner) into `into` [B, M, hw, F] at
// (block[e], corner_index [B, E, hw, 4]) for the edges with block[e] ≥ 0.
at::Tensor scatter_corners(const at::Tensor& into, const std::vector<int64_t>& block, const at::Tensor& corner_index,
                           const at::Tensor& values) {
  std::vector<int64_t> rows, targets;
  for (size_t e = 0; e < block.size(); ++e) {
    if (block[e] >= 0) {
      rows.push_back(static_cast<int64_t>(e));
      targets.push_back(block[e]);
    }
  }
  if (rows.empty()) return into;
  const at::Device device = into.device();
  const int64_t b = into.size(0), m = into.size(1), hw = into.size(2), f = into.size(3);
  const at::Tensor edges = long_tensor(rows, device);
  const at::Tensor base = at::arange(b, corner_index.options()).view({b, 1, 1, 1}) * (m * hw) +
                          long_tensor(targets, device).view({1, -1, 1, 1}) * hw;
  const at::Tensor flat = (base + corner_index.index_select(1, edges)).reshape(-1);
  return into.reshape({b * m * hw, f})
      .index_add(0, flat, values.index_select(1, edges).reshape({-1, f}))
      .view({b, m, hw, f});
}

}  // namespace

EdgeTerms edge_terms_torch(const Linearization& lin) {
  const at::Tensor& r = lin.residual;
  const at::Tensor& w = lin.weight;
  EdgeTerms t;
  const at::Tensor w_ji = lin.jac_pose_i * w.unsqueeze(-1);  // [B, E, hw, R, 6]
  const at::Tensor w_jj = lin.jac_pose_j * w.unsqueeze(-1);
  t.h_ii = at::einsum("bepri,beprj->beij", {w_ji, lin.jac_pose_i});
  t.h_ij = at::einsum("bepri,beprj->beij", {w_ji, lin.jac_pose_j});
  t.h_jj = at::einsum("bepri,beprj->beij", {w_jj, lin.jac_pose_j});
  t.v_i = at::einsum("bepri,bepr->bei", {w_ji, r});
  t.v_j = at::einsum("bepri,bepr->bei", {w_jj, r});
  t.e_i = at::einsum("bepri,bepr->beip", {w_ji, lin.jac_disp});
  t.e_j = at::einsum("bepri,bepr->beip", {w_jj, lin.jac_disp});
  t.w = (w * lin.jac_disp * r).sum(-1);
  if (!lin.jac_sample.defined()) {
    t.c = (w * lin.jac_disp * lin.jac_disp).sum(-1);
  } else {
    const int64_t rows = r.size(3);
    const at::Tensor ws = w.narrow(-1, rows - 2, 2) * lin.jac_sample;  // W·J_s [B, E, hw, 2]
    // A geometry row's depth terms, own |J_d| and sample |J_s|: the diagonal w·|a_k|·‖a‖₁ dominates the dropped
    // own–sample cross terms (fused_pixel.h pixel_terms).
    const at::Tensor sample_abs = lin.jac_sample.abs(), disp_abs = lin.jac_disp.abs();
    const at::Tensor row_sample_abs = at::cat({at::zeros_like(disp_abs.narrow(-1, 0, rows - 2)), sample_abs}, -1);
    t.c = (w * disp_abs * (disp_abs + row_sample_abs)).sum(-1);
    t.c_sample = (w.narrow(-1, rows - 2, 2) * sample_abs * (disp_abs.narrow(-1, rows - 2, 2) + sample_abs)).sum(-1);
    t.w_sample = (ws * r.narrow(-1, rows - 2, 2)).sum(-1);
    t.e_sample_i = at::einsum("bepri,bepr->bepi", {lin.jac_pose_i.narrow(-2, rows - 2, 2), ws});
    t.e_sample_j = at::einsum("bepri,bepr->bepi", {lin.jac_pose_j.narrow(-2, rows - 2, 2), ws});
  }
  return t;
}

ReducedSystem reduce_edge_terms(const EdgeTerms& terms, const at::Tensor& corner_index, const at::Tensor& corner_weight,
                                const at::Tensor& eta, const SystemLayout& layout, const BaOptions& options) {
  const int64_t b = terms.c.size(0), hw = terms.c.size(2);
  const int64_t n = layout.num_frames, p = layout.num_poses;
  const at::Device device = terms.c.device();
  const at::TensorOptions opts = terms.c.options();
  const bool geometry = terms.c_sample.defined();

  const at::Tensor frame_i = long_tensor(layout.edge_frame_i, device);
  at::Tensor c = at::zeros({b, n, hw}, opts).index_add(1, frame_i, terms.c) + 1e-7;
  if (eta.defined()) c = c + options.eta_factor * eta.reshape({b, n, hw});
  at::Tensor w_disp = at::zeros({b, n, hw}, opts).index_add(1, frame_i, terms.w);
  // The geometry rows' terms at the corners of their samples in frame jj[e].
  at::Tensor e_sample_i, e_sample_j;
  if (geometry) {
    const at::Tensor corner = corner_weight.unsqueeze(-1);  // [B, E, hw, 4, 1]
    c = c + scatter_corners(at::zeros({b, n, hw, 1}, opts), layout.edge_frame_j, corner_index,
                            terms.c_sample.unsqueeze(-1).unsqueeze(-2) * corner)
                .squeeze(-1);
    w_disp = w_disp + scatter_corners(at::zeros({b, n, hw, 1}, opts), layout.edge_frame_j, corner_index,
                                      terms.w_sample.unsqueeze(-1).unsqueeze(-2) * corner)
                          .squeeze(-1);
    // J_ξᵀ·W·J_s·b_k [B, E, hw, 4, 6].
    e_sample_i = terms.e_sample_i.unsqueeze(-2) * corner;
    e_sample_j = terms.e_sample_j.unsqueeze(-2) * corner;
  }
  ReducedSystem out;
  out.inv_c = 1.0 / c;
  out.w_disp = w_disp;

  const int64_t num_s = static_cast<int64_t>(layout.s_blocks.size());
  const int64_t num_e = static_cast<int64_t>(layout.e_blocks.size());
  at::Tensor s_blocks = at::zeros({b, num_s, 6, 6}, opts);
  s_blocks = index_add_valid(s_blocks, layout.edge_s_ii, terms.h_ii);
  s_blocks = index_add_valid(s_blocks, layout.edge_s_ij, terms.h_ij);
  s_blocks = index_add_valid(s_blocks, layout.edge_s_ji, terms.h_ij.transpose(-1, -2));
  s_blocks = index_add_valid(s_blocks, layout.edge_s_jj, terms.h_jj);
  at::Tensor rhs = at::zeros({b, p, 6}, opts);
  rhs = index_add_valid(rhs, layout.edge_pose_i, terms.v_i);
  rhs = index_add_valid(rhs, layout.edge_pose_j, terms.v_j);
  at::Tensor e_blocks = at::zeros({b, num_e, 6, hw}, opts);
  e_blocks = index_add_valid(e_blocks, layout.edge_e_i, terms.e_i);
  e_blocks = index_add_valid(e_blocks, layout.edge_e_j, terms.e_j);
  if (geometry && num_e > 0) {
    at::Tensor by_pixel = e_blocks.transpose(2, 3);  // [B, K, hw, 6]
    by_pixel = scatter_corners(by_pixel, layout.edge_e_sample_i, corner_index, e_sample_i);
    by_pixel = scatter_corners(by_pixel, layout.edge_e_sample_j, corner_index, e_sample_j);
    e_blocks = by_pixel.transpose(2, 3).contiguous();
  }

  if (num_e > 0) {
    const at::Tensor block_pose = long_tensor(block_rows(layout.e_blocks, true), device);
    const at::Tensor block_frame = long_tensor(block_rows(layout.e_blocks, false), device);
    const at::Tensor eq = e_blocks * out.inv_c.index_select(1, block_frame).unsqueeze(2);  // E·C⁻¹ [B, K, 6, hw]
    // Schur fill −E_a C⁻¹ E_bᵀ, in chunks of pairs to bound the gathered memory.
    const int64_t pairs = static_cast<int64_t>(layout.pair_a.size());
    const int64_t chunk = std::max<int64_t>(1, (int64_t{1} << 24) / std::max<int64_t>(1, b * 6 * hw));
    const at::Tensor pa = long_tensor(layout.pair_a, device), pb = long_tensor(layout.pair_b, device);
    const at::Tensor ps = long_tensor(layout.pair_s, device);
    for (int64_t start = 0; start < pairs; start += chunk) {
      const int64_t len = std::min(chunk, pairs - start);
      const at::Tensor prod = at::einsum("bpih,bpjh->bpij", {eq.index_select(1, pa.narrow(0, start, len)),
                                                             e_blocks.index_select(1, pb.narrow(0, start, len))});
      s_blocks = s_blocks.index_add(1, ps.narrow(0, start, len), -prod);
    }
    const at::Tensor ew = (eq * out.w_disp.index_select(1, block_frame).unsqueeze(2)).sum(-1);  // [B, K, 6]
    rhs = rhs.index_add(1, block_pose, -ew);
  }
  out.s_blocks = s_blocks;
  out.rhs = rhs;
  out.e_blocks = e_blocks;
  return out;
}

ReducedSystem assemble_torch(const Linearization& lin, const at::Tensor& eta, const SystemLayout& layout,
                             const BaOptions& options) {
  return reduce_edge_terms(edge_terms_torch(lin), lin.corner_index, lin.corner_weight, eta, layout, options);
}

}  // namespace fslam::ba
