// The Bi-Consistent Bundle Adjustment layer (DESIGN.md §4 ba/, §7; the mathematics in docs/bi_ba.md).
//
// Minimises Σ_e Σ_u ω·‖r_flow‖² + (1 − mean ω)·‖r_geo‖² (both scaled by options.weight_scale, the geometry term
// only where ‖r_geo‖ < τ) over the non-fixed poses and every frame's inverse depth, by options.steps
// Gauss–Newton / Levenberg–Marquardt steps with the Schur complement on the depths. Poses are updated by the left
// retraction T ← Exp(ξ)·T, inverse depths by d ← max(d + Δd, min_disp) (d + Δd above reset_disp_above → 0 first).
//
// Implementation::kTorch is differentiable by autograd (gradients reach target, weight and eta, and the input
// poses and disps); Implementation::kFused is the inference path (CPU, or CUDA in a build with CUDA kernels; no
// autograd).
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <cstdint>
#include <string>
#include <vector>

#include "fslam/ba/options.h"

namespace fslam::ba {

struct BaProblem {
  at::Tensor poses;       // [B, N, 7] world→camera (tx, ty, tz, qx, qy, qz, qw), float32 or float64
  at::Tensor disps;       // [B, N, h, w] inverse depth on the SLAM grid
  at::Tensor intrinsics;  // [B, N, 4] fx, fy, cx, cy on the grid
  at::Tensor ii, jj;      // [E] int64 edges ii[e] → jj[e], ii != jj
  at::Tensor target;      // [B, E, h, w, 2] corrected correspondences u_i + F_ij in frame jj[e] (grid pixels)
  at::Tensor weight;      // [B, E, h, w, 2] ω in [0, 1]
  at::Tensor eta;         // [B, N, h, w] ≥ 0 per-pixel depth damping, or undefined (0)
};

struct BaSummary {
  int64_t steps = 0;
  // Steps in which the reduced system of some batch element could not be factorised (that element kept its state
  // for that step: zero update).
  int64_t failed_steps = 0;
  // Σ weight·residual² (all batch elements) at each step's linearisation point.
  std::vector<double> cost;
  // Residual rows with non-zero weight at each step: flow pixels valid, geometry pixels active (gated).
  std::vector<int64_t> valid_flow_pixels;
  std::vector<int64_t> active_geometry_pixels;

  bool IsSolutionUsable() const { return failed_steps == 0; }
  std::string BriefReport() const;
};

struct BaResult {
  at::Tensor poses;  // [B, N, 7] (the first fixed_poses bit-identical to the input)
  at::Tensor disps;  // [B, N, h, w] ≥ min_disp
  BaSummary summary;
};

// Whether Implementation::kFused runs on tensors of this device (CPU always; CUDA when the kernels are built in).
bool fused_supports(const at::Device& device);

// Throws fslam::Error for malformed inputs (shapes, dtypes, devices, edge indices) or options.
BaResult bundle_adjust(const BaProblem& problem, const BaOptions& options);

}  // namespace fslam::ba
