// The solve of one Gauss–Newton step on the reduced camera system (system_assembly.h) and the back-substitution
// of the depth updates (docs/bi_ba.md).
#pragma once

#include <ATen/core/Tensor.h>

#include "fslam/ba/options.h"
#include "system_assembly.h"
#include "system_layout.h"

namespace fslam::ba {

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
