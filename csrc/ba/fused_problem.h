// The inputs of the fused BA kernels for one Gauss–Newton step, checked and prepared once (fused_linearize.cpp):
// the edges on the host, each edge's relative poses and intrinsics (fused::EdgeGeometry), the per-pixel constants
// and the contiguous per-pixel inputs. Shared by linearize_fused and the CPU's direct assembly (fused_direct.h).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

#include "fslam/ba/options.h"
#include "fused_pixel.h"

namespace fslam::ba {

struct FusedProblem {
  int64_t batch = 0;
  std::vector<int64_t> ii, jj;                // [E] on the host
  std::vector<fused::EdgeGeometry> geometry;  // [B·E], batch-major
  fused::PixelConstants constants{};
  at::Tensor disps, target, weight;  // contiguous, on the problem's device
};

// The arguments of linearize_fused (residuals.h), checked: a clear error names a wrong shape, dtype, device or edge.
FusedProblem prepare_fused_problem(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                   const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target,
                                   const at::Tensor& weight, const BaOptions& options);

}  // namespace fslam::ba
