// Random inputs for the Lie-group tests, including the edge cases of the closed forms.
#pragma once

#include <ATen/ATen.h>

#include <cmath>

#include "fslam/geom/se3.h"

namespace fslam::testing {

// Rotation vectors of the given angles (random axes), [n, 3] float64.
inline at::Tensor rotation_vectors(const std::vector<double>& angles, uint64_t seed) {
  at::manual_seed(seed);
  const int64_t n = static_cast<int64_t>(angles.size());
  at::Tensor axes = at::randn({n, 3}, at::kDouble);
  axes = axes / axes.norm(2, -1, true);
  return axes * at::tensor(angles, at::kDouble).unsqueeze(-1);
}

// Angles spanning the regimes: exactly 0, tiny, around the Taylor threshold, generic, and near π.
inline std::vector<double> edge_case_angles() {
  return {0.0, 1e-12, 1e-8, 1e-5, 1e-3, 0.0999, 0.1, 0.1001, 0.5, 1.0, 2.0, 3.0, M_PI - 1e-3, M_PI - 1e-6};
}

// se(3) vectors with the edge-case rotation angles and random translations.
inline at::Tensor se3_tangents(uint64_t seed) {
  const at::Tensor phi = rotation_vectors(edge_case_angles(), seed);
  const at::Tensor tau = at::randn({phi.size(0), 3}, at::kDouble);
  return at::cat({tau, phi}, -1);
}

}  // namespace fslam::testing
