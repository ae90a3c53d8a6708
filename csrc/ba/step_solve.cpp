#include "step_solve.h"

#include <ATen/ATen.h>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>

#include "fslam/device/host_read.h"
#include "fslam/device/upload.h"
#include "system_layout.h"

namespace fslam::ba {
namespace {

// dz = C⁻¹ (w − Eᵀ x), zero where failed.
at::Tensor back_substitute(const ReducedSystem& system, const SystemLayout& layout, const at::Tensor& dx,
                           const at::Tensor& failed) {
  at::Tensor rhs = system.w_disp;
  if (!layout.e_blocks.empty()) {
    const at::Device device = system.e_blocks.device();
    const at::Tensor pose = long_tensor(block_rows(layout.e_blocks, true), device);
    const at::Tensor frame = long_tensor(block_rows(layout.e_blocks, false), device);
    const at::Tensor dx_blocks = dx.to(system.e_blocks.scalar_type()).index_select(1, pose);  // [B, K, 6]
    const at::Tensor etx = (system.e_blocks * dx_blocks.unsqueeze(-1)).sum(2);                // [B, K, hw]
    rhs = rhs - at::zeros_like(system.w_disp).index_add(1, frame, etx);
  }
  const at::Tensor dz = system.inv_c * rhs;
  return at::where(failed.view({-1, 1, 1}), at::zeros_like(dz), dz);
}

}  // namespace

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
  if (device::read_bool(failed.any())) {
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
  const int64_t num_s = static_cast<int64_t>(layout.s_blocks.size());
  // Blocks and right-hand side in one read (a synchronisation on a GPU).
  const at::Tensor system_cpu = device::read_to_host(
      at::cat({system.s_blocks.reshape({b, num_s * 36}), system.rhs.reshape({b, dim})}, 1), at::kDouble);
  const at::Tensor blocks = system_cpu.narrow(1, 0, num_s * 36).contiguous();
  const at::Tensor rhs = system_cpu.narrow(1, num_s * 36, dim).contiguous();
  at::Tensor dx = at::zeros({b, p, 6}, rhs.options());
  at::Tensor failed = at::zeros({b}, rhs.options().dtype(at::kBool));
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
  out.failed = device::upload(failed, system.rhs.device());
  out.dx = device::upload(dx, system.rhs.device()).to(system.rhs.scalar_type());
  out.dz = back_substitute(system, layout, out.dx, out.failed);
  return out;
}

}  // namespace fslam::ba
