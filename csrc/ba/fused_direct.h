// One Gauss–Newton step's reduced camera system on the CPU straight from the problem, without the linearisation's
// arrays: the same values as linearize_fused → assemble_fused (bit for bit: every row is rounded to the problem's
// dtype as those arrays store it), but each edge's rows live in one pixel's scratch, from which its pixel terms and
// pose blocks are summed at once. The stored path writes and reads back ≈ 240 bytes per pixel-edge of Jacobians
// (most of them zeros, with a classical flow), which made the linearisation memory-bound.
//
// Two passes over the edges: the flow rows' support (which pixels of a frame have a confident flow row on some edge
// leaving it: the geometry rows need the support of frame j), then the rows and their sums, an edge per thread
// (parallel_for_each.h); then the fixed-order reduction (reduce_edge_terms_cpu). The GPU keeps the stored path.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

#include "fslam/ba/options.h"
#include "system_assembly.h"
#include "system_layout.h"

namespace fslam::ba {

struct DirectStep {
  ReducedSystem system;
  // [cost Σ ω·r², valid flow pixels, active geometry pixels] (float64), as the step's summary of a Linearization.
  at::Tensor summary;
};

// A step's summary from its per-edge sums, totalled in edge order (so the same for every thread count).
at::Tensor step_summary_of_edges(const std::vector<double>& cost, const std::vector<int64_t>& valid,
                                 const std::vector<int64_t>& active);

// The arguments of linearize_fused (residuals.h) on CPU tensors, and assemble_fused's (system_assembly.h).
DirectStep assemble_fused_direct_cpu(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                     const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target,
                                     const at::Tensor& weight, const at::Tensor& eta, const SystemLayout& layout,
                                     const BaOptions& options);

}  // namespace fslam::ba
