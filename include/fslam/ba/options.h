// Options of the Bi-Consistent Bundle Adjustment layer (DESIGN.md §4 ba/, §7 "Bi-Consistent BA").
//
// One struct serves every call site (train / frontend / backend / filler); the config maps onto it 1:1. The
// defaults are the training call site's (DROID-SLAM's values). The mathematics is in docs/bi_ba.md.
#pragma once

#include <cstdint>
#include <string>

namespace fslam::ba {

// Which implementation assembles and solves the normal equations (both share the residuals and Jacobians).
enum class Implementation {
  // ATen ops only (einsum / index_add / Cholesky in float64): autograd differentiates through it (training).
  kTorch,
  // Our CPU kernel (at::parallel_for over edges and Schur pairs, fixed-order float64 reductions) and Eigen's
  // sparse Cholesky (float64) for the reduced camera system. No autograd (inference: frontend, backend).
  kFused,
};

struct BaOptions {
  // Gauss–Newton / LM steps per call (the paper: 2 per flow update). ≥ 1.
  int64_t steps = 2;
  // Constant LM damping added to every diagonal entry of the reduced camera system: S_kk += ep + lm·S_kk. ≥ 0.
  double ep = 0.1;
  // Relative LM damping (see ep). ≥ 0.
  double lm = 1e-4;
  // Factor on the network's per-pixel depth damping η added to the depth block: C += eta_factor·η + 1e-7. ≥ 0.
  double eta_factor = 1.0;
  // The first `fixed_poses` poses are constants (gauge and scale: 2 in training, 1 in the backend). ≥ 0; a call
  // with every pose fixed optimises the depths only.
  int64_t fixed_poses = 2;
  // Poses only: every inverse depth is a constant (DROID-SLAM's ba(..., motion_only=True), which its trajectory
  // filler uses): the reduced system is H itself and the depths are returned unchanged.
  bool motion_only = false;
  // Add the geometry consistency residual (Bi-Consistent BA). false gives DROID-SLAM's flow-only BA.
  bool use_geometry = true;
  // Geometry residual gate τ in grid pixels: only pixels with ‖r_geo‖ < τ at the linearisation point count. > 0.
  double geometry_tau = 1.0;
  // Global scale of both residuals' weights (DROID-SLAM's 0.001). > 0.
  double weight_scale = 1e-3;
  // Inverse depths are clamped to ≥ min_disp after every step (DESIGN.md §3). ≥ 0.
  double min_disp = 1e-3;
  // > 0: inverse depths above it are set to 0 after every step, before the clamp (DROID-SLAM geom/ba.py BA, its
  // training BA: a point nearer than 1/10 of the normalised scene scale is a divergence, restarted from far away).
  // 0 = off (DROID-SLAM's inference BA only clamps). Set by the training call site (train::run_graph_iterations).
  double reset_disp_above = 0;
  Implementation implementation = Implementation::kTorch;

  // Throws fslam::Error naming the field, its value and the constraint when the options are not usable.
  void check() const;
};

// "torch" | "fused" ↔ Implementation; an unknown name is an fslam::Error naming it.
Implementation parse_implementation(const std::string& name);
std::string implementation_name(Implementation implementation);

}  // namespace fslam::ba
