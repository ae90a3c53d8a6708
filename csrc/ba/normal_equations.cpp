#include "fslam/ba/normal_equations.h"

#include <ATen/ATen.h>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <map>

#include "edge_terms.h"
#include "fslam/util/check.h"

namespace fslam::ba {
namespace {

at::Tensor long_tensor(const std::vector<int64_t>& values, const at::Device& device) {
  return at::tensor(values, at::TensorOptions().dtype(at::kLong)).to(device);
}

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

std::vector<int64_t> block_rows(const std::vector<std::pair<int64_t, int64_t>>& blocks, bool first) {
  std::vector<int64_t> out;
  out.reserve(blocks.size());
  for (const auto& block : blocks) out.push_back(first ? block.first : block.second);
  return out;
}

// dz = C⁻¹ (w − Eᵀ x), zero where failed.
at::Tensor back_substitute(const ReducedSystem& system, const SystemLayout& layout, const at::Tensor& dx,
                           const at::Tensor& failed) {
  at::Tensor rhs = system.w_disp;
  if (!layout.e_blocks.empty()) {
    const at::Device device = system.e_blocks.device();
    const at::Tensor pose = long_tensor(block_rows(layout.e_blocks, true), device);
    const at::Tensor frame = long_tensor(block_rows(layout.e_blocks, false), device);
    const at::Tensor dx_blocks = dx.to(system.e_blocks.scalar_type()).index_select(1, pose);  // [B, K, 6]
    const at::Tensor etx = (system.e_blocks * dx_blocks.unsqueeze(-1)).sum(2);               // [B, K, hw]
    rhs = rhs - at::zeros_like(system.w_disp).index_add(1, frame, etx);
  }
  const at::Tensor dz = system.inv_c * rhs;
  return at::where(failed.view({-1, 1, 1}), at::zeros_like(dz), dz);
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

SystemLayout make_layout(const at::Tensor& ii, const at::Tensor& jj, int64_t num_frames, int64_t fixed_poses,
                         bool geometry, bool motion_only) {
  FSLAM_CHECK(ii.dim() == 1 && jj.dim() == 1 && ii.size(0) == jj.size(0), "ii and jj must be [E], got ", ii.sizes(),
              " and ", jj.sizes());
  FSLAM_CHECK(num_frames >= 1 && fixed_poses >= 0, "num_frames must be ≥ 1 and fixed_poses ≥ 0");
  const at::Tensor ii_cpu = ii.to(at::kCPU, at::kLong).contiguous(), jj_cpu = jj.to(at::kCPU, at::kLong).contiguous();
  const int64_t* pi = ii_cpu.data_ptr<int64_t>();
  const int64_t* pj = jj_cpu.data_ptr<int64_t>();
  const int64_t edges = ii.size(0);
  SystemLayout layout;
  layout.num_frames = num_frames;
  layout.fixed_poses = fixed_poses;
  layout.num_poses = std::max<int64_t>(num_frames - fixed_poses, 0);
  auto pose_of = [&](int64_t frame) { return frame >= fixed_poses ? frame - fixed_poses : -1; };

  std::map<std::pair<int64_t, int64_t>, int64_t> s_map, e_map;
  for (int64_t e = 0; e < edges; ++e) {
    FSLAM_CHECK(pi[e] >= 0 && pi[e] < num_frames && pj[e] >= 0 && pj[e] < num_frames, "edge ", e, " (", pi[e], ", ",
                pj[e], ") has a frame outside [0, ", num_frames, ")");
    FSLAM_CHECK(pi[e] != pj[e], "edge ", e, " links frame ", pi[e], " to itself (ii == jj is not allowed)");
    const int64_t ki = pose_of(pi[e]), kj = pose_of(pj[e]);
    if (ki >= 0) {
      s_map[{ki, ki}] = 0;
      if (!motion_only) e_map[{ki, pi[e]}] = 0;
    }
    if (kj >= 0) {
      s_map[{kj, kj}] = 0;
      if (!motion_only) e_map[{kj, pi[e]}] = 0;
    }
    if (ki >= 0 && kj >= 0) {
      s_map[{ki, kj}] = 0;
      s_map[{kj, ki}] = 0;
    }
    if (geometry && !motion_only) {
      if (ki >= 0) e_map[{ki, pj[e]}] = 0;
      if (kj >= 0) e_map[{kj, pj[e]}] = 0;
    }
  }
  // E blocks grouped by frame; every ordered pair within a frame fills S.
  std::vector<std::vector<int64_t>> blocks_of_frame(num_frames);
  int64_t index = 0;
  for (auto& [key, value] : e_map) {
    value = index++;
    layout.e_blocks.push_back(key);
    blocks_of_frame[key.second].push_back(value);
  }
  for (const auto& blocks : blocks_of_frame) {
    for (int64_t a : blocks) {
      for (int64_t b : blocks) s_map[{layout.e_blocks[a].first, layout.e_blocks[b].first}] = 0;
    }
  }
  index = 0;
  for (auto& [key, value] : s_map) {
    value = index++;
    layout.s_blocks.push_back(key);
  }
  auto s_index = [&](int64_t k, int64_t l) { return (k >= 0 && l >= 0) ? s_map.at({k, l}) : int64_t{-1}; };
  for (int64_t e = 0; e < edges; ++e) {
    const int64_t ki = pose_of(pi[e]), kj = pose_of(pj[e]);
    layout.edge_pose_i.push_back(ki);
    layout.edge_pose_j.push_back(kj);
    layout.edge_s_ii.push_back(s_index(ki, ki));
    layout.edge_s_ij.push_back(s_index(ki, kj));
    layout.edge_s_ji.push_back(s_index(kj, ki));
    layout.edge_s_jj.push_back(s_index(kj, kj));
    const bool coupled = !motion_only;
    layout.edge_e_i.push_back(coupled && ki >= 0 ? e_map.at({ki, pi[e]}) : -1);
    layout.edge_e_j.push_back(coupled && kj >= 0 ? e_map.at({kj, pi[e]}) : -1);
    layout.edge_frame_i.push_back(pi[e]);
    layout.edge_frame_j.push_back(pj[e]);
    layout.edge_e_sample_i.push_back(coupled && geometry && ki >= 0 ? e_map.at({ki, pj[e]}) : -1);
    layout.edge_e_sample_j.push_back(coupled && geometry && kj >= 0 ? e_map.at({kj, pj[e]}) : -1);
  }
  for (const auto& blocks : blocks_of_frame) {
    for (int64_t a : blocks) {
      for (int64_t b : blocks) {
        layout.pair_a.push_back(a);
        layout.pair_b.push_back(b);
        layout.pair_s.push_back(s_map.at({layout.e_blocks[a].first, layout.e_blocks[b].first}));
      }
    }
  }
  return layout;
}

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
  t.c = (w * lin.jac_disp * lin.jac_disp).sum(-1);
  t.w = (w * lin.jac_disp * r).sum(-1);
  if (lin.jac_sample.defined()) {
    const int64_t rows = r.size(3);
    const at::Tensor ws = w.narrow(-1, rows - 2, 2) * lin.jac_sample;  // W·J_s [B, E, hw, 2]
    t.c_sample = (ws * lin.jac_sample).sum(-1);
    t.w_sample = (ws * r.narrow(-1, rows - 2, 2)).sum(-1);
    t.e_sample_i = at::einsum("bepri,bepr->bepi", {lin.jac_pose_i.narrow(-2, rows - 2, 2), ws});
    t.e_sample_j = at::einsum("bepri,bepr->bepi", {lin.jac_pose_j.narrow(-2, rows - 2, 2), ws});
  }
  return t;
}

ReducedSystem reduce_edge_terms(const EdgeTerms& terms, const at::Tensor& corner_index,
                                const at::Tensor& corner_weight, const at::Tensor& eta, const SystemLayout& layout,
                                const BaOptions& options) {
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

at::Tensor dense_reduced_matrix(const ReducedSystem& system, const SystemLayout& layout, const BaOptions& options) {
  const int64_t b = system.rhs.size(0), p = layout.num_poses;
  at::Tensor dense = at::zeros({b, p * p, 6, 6}, system.s_blocks.options());
  if (!layout.s_blocks.empty()) {
    std::vector<int64_t> keys;
    for (const auto& [k, l] : layout.s_blocks) keys.push_back(k * p + l);
    dense = dense.index_add(1, long_tensor(keys, system.s_blocks.device()), system.s_blocks);
  }
  dense = dense.view({b, p, p, 6, 6}).permute({0, 1, 3, 2, 4}).reshape({b, 6 * p, 6 * p});
  const at::Tensor diag = dense.diagonal(0, -2, -1);
  return dense + at::diag_embed(options.ep + options.lm * diag);
}

StepSolution solve_dense(const ReducedSystem& system, const SystemLayout& layout, const BaOptions& options) {
  const int64_t b = system.rhs.size(0), p = layout.num_poses;
  StepSolution out;
  if (p == 0) {
    out.dx = at::zeros({b, 0, 6}, system.rhs.options());
    out.failed = at::zeros({b}, system.rhs.options().dtype(at::kBool));
    out.dz = back_substitute(system, layout, out.dx, out.failed);
    return out;
  }
  const at::Tensor s = dense_reduced_matrix(system, layout, options).to(at::kDouble);
  const at::Tensor g = system.rhs.reshape({b, 6 * p, 1}).to(at::kDouble);
  const at::Tensor finite = at::isfinite(s).flatten(1).all(1) & at::isfinite(g).flatten(1).all(1);
  auto [chol, info] = at::linalg_cholesky_ex(at::where(finite.view({b, 1, 1}), s, at::zeros_like(s)));
  at::Tensor failed = (info != 0) | ~finite;
  at::Tensor rhs = g;
  if (failed.any().item<bool>()) {
    // Replace failed systems by I·x = 0: a zero update for them, and finite gradients for the rest.
    const at::Tensor mask = failed.view({b, 1, 1});
    const at::Tensor eye = at::eye(6 * p, s.options()).expand_as(s);
    chol = at::linalg_cholesky(at::where(mask, eye, s));
    rhs = at::where(mask, at::zeros_like(g), g);
  }
  const at::Tensor dx = at::cholesky_solve(rhs, chol, /*upper=*/false);
  out.failed = failed;
  out.dx = dx.view({b, p, 6}).to(system.rhs.scalar_type());
  out.dz = back_substitute(system, layout, out.dx, failed);
  return out;
}

StepSolution solve_sparse(const ReducedSystem& system, const SystemLayout& layout, const BaOptions& options) {
  const int64_t b = system.rhs.size(0), p = layout.num_poses, dim = 6 * p;
  // The reduced system is small (6×6 blocks); on a GPU only it travels to the host, E and C stay.
  const at::Tensor blocks = system.s_blocks.to(at::kCPU, at::kDouble).contiguous();
  const at::Tensor rhs = system.rhs.to(at::kCPU, at::kDouble).contiguous();
  at::Tensor dx = at::zeros({b, p, 6}, rhs.options());
  at::Tensor failed = at::zeros({b}, rhs.options().dtype(at::kBool));
  const int64_t num_s = static_cast<int64_t>(layout.s_blocks.size());
  for (int64_t batch = 0; batch < b && p > 0; ++batch) {
    const double* block = blocks.data_ptr<double>() + batch * num_s * 36;
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<size_t>(num_s) * 21);
    bool finite = true;
    for (int64_t s = 0; s < num_s; ++s) {
      const auto [k, l] = layout.s_blocks[s];
      if (k < l) continue;  // lower triangle only
      for (int r = 0; r < 6; ++r) {
        for (int c = 0; c < 6; ++c) {
          const int64_t row = 6 * k + r, col = 6 * l + c;
          if (row < col) continue;
          double value = block[s * 36 + r * 6 + c];
          if (row == col) value += options.ep + options.lm * value;
          finite = finite && std::isfinite(value);
          triplets.emplace_back(row, col, value);
        }
      }
    }
    // Poses without any block still get the constant damping on their diagonal.
    for (int64_t row = 0; row < dim; ++row) triplets.emplace_back(row, row, 0.0);
    Eigen::Map<const Eigen::VectorXd> g(rhs.data_ptr<double>() + batch * dim, dim);
    finite = finite && g.allFinite();
    bool ok = false;
    if (finite) {
      Eigen::SparseMatrix<double> matrix(dim, dim);
      matrix.setFromTriplets(triplets.begin(), triplets.end());
      for (int64_t row = 0; row < dim; ++row) {
        if (matrix.coeff(row, row) == 0.0) matrix.coeffRef(row, row) = options.ep;
      }
      Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower> solver(matrix);
      if (solver.info() == Eigen::Success) {
        const Eigen::VectorXd x = solver.solve(g);
        if (solver.info() == Eigen::Success && x.allFinite()) {
          std::copy(x.data(), x.data() + dim, dx.data_ptr<double>() + batch * dim);
          ok = true;
        }
      }
    }
    failed.data_ptr<bool>()[batch] = !ok;
  }
  StepSolution out;
  out.failed = failed.to(system.rhs.device());
  out.dx = dx.to(system.rhs.options());
  out.dz = back_substitute(system, layout, out.dx, out.failed);
  return out;
}

}  // namespace fslam::ba
