// Robust reweighting of fixed flow targets (iteratively reweighted least squares with the Cauchy loss).
//
// A learned source re-weighs every correspondence at every update from what it sees at the current estimate
// (DROID-SLAM's update operator); a source with fixed targets (the classical one) would otherwise keep a wrong but
// self-consistent flow — a repetitive pattern matched one period off — at full weight for the edge's lifetime. Each
// update scales the confidences by the Cauchy loss's IRLS weight of the residual at the current poses and depths,
// ρ'(r²) = 1 / (1 + (r/c)²), as robust bundle adjusters do (Ceres' CauchyLoss, COLMAP's loss_function_type).
//
// The scale c is per edge: c = max(floor, 2.385 · median(r) / 1.1774) over the edge's confident pixels — the Cauchy
// loss's 95 %-efficiency constant 2.385 times the noise σ that the median of a 2-D Gaussian's norm (σ·√(2 ln 2) =
// 1.1774 σ) estimates. An edge far from converged (a new keyframe's) has a large median and keeps nearly uniform
// weights; on a converged edge the correspondences several σ off lose most of their weight.
#pragma once

#include <ATen/core/Tensor.h>

namespace fslam::slam {

// weight, target, coords: [B, E, h, w, 2] (coords: where the current poses and depths put each grid pixel in frame
// j; non-finite where there is no projection, which keeps its weight). floor: grid px, > 0. Returns the reweighted
// confidences, same shape; an edge without a confident pixel is returned as it is.
at::Tensor cauchy_reweighted(const at::Tensor& weight, const at::Tensor& target, const at::Tensor& coords,
                             double floor);

// The same at the map's current state: coords are where poses [B, N, 7] (world→camera), disps [B, N, h, w] and
// intrinsics [B, N, 4] put each pixel of frame ii[e] in frame jj[e] (geom::project_edges; no projection where the
// point is not in front of camera j by geom::kMinDepth). On the CPU one pass per edge over its pixels, in float64:
// the composite's [B, E, h, w, 4] temporaries made its projection two thirds of the reweighting's time, 7 % of a
// classical run. On other devices: geom::project_edges, then cauchy_reweighted.
at::Tensor cauchy_reweighted_at_map(const at::Tensor& weight, const at::Tensor& target, const at::Tensor& poses,
                                    const at::Tensor& disps, const at::Tensor& intrinsics, const at::Tensor& ii,
                                    const at::Tensor& jj, double floor);

}  // namespace fslam::slam
