// Exact synthetic BA problems for the ba/ tests: a smooth random height field Z = f(X, Y) in the world, cameras
// looking along +Z and moving sideways, every frame's inverse depth ray-cast from the same surface (so the views
// are mutually consistent, as the geometry residual needs), and the flow targets induced by the true state.
#pragma once

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "fslam/ba/bundle_adjustment.h"
#include "fslam/geom/projective.h"
#include "fslam/geom/se3.h"

namespace fslam::ba::testing {

enum class GraphKind { kBand, kRandom };

struct SceneOptions {
  int64_t frames = 8;
  int64_t h = 24, w = 32;
  uint64_t seed = 1;
  GraphKind graph = GraphKind::kBand;
  int64_t band = 2;                 // |i − j| ≤ band (both directions)
  double spacing = 0.12;            // camera translation per frame along x
  double surface_amplitude = 0.15;  // of each of the three sinusoids of the height field
  at::ScalarType dtype = at::kDouble;
};

struct Scene {
  at::Tensor poses, disps, intrinsics, ii, jj;  // the truth
  at::Tensor target, weight;                    // induced from the truth (also outside the image); ω ∈ [0.5, 1]
  at::Tensor valid;                             // [B, E, h, w] truth projection valid
};

// Symmetric edge lists.
inline std::pair<at::Tensor, at::Tensor> make_graph(int64_t n, GraphKind kind, int64_t band, uint64_t seed) {
  std::set<std::pair<int64_t, int64_t>> edges;
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t j = 0; j < n; ++j) {
      if (i != j && std::abs(i - j) <= (kind == GraphKind::kBand ? band : 1)) edges.insert({i, j});
    }
  }
  if (kind == GraphKind::kRandom) {
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int64_t> frame(0, n - 1);
    for (int64_t k = 0; k < 2 * n; ++k) {
      const int64_t i = frame(rng), j = frame(rng);
      if (i != j && std::abs(i - j) <= 4) {
        edges.insert({i, j});
        edges.insert({j, i});
      }
    }
  }
  std::vector<int64_t> ii, jj;
  for (const auto& [i, j] : edges) {
    ii.push_back(i);
    jj.push_back(j);
  }
  return {at::tensor(ii, at::kLong), at::tensor(jj, at::kLong)};
}

// Height field of the world surface (float64).
struct Surface {
  double z0 = 3.0;
  double a[3], fx[3], fy[3], ph[3];
  at::Tensor operator()(const at::Tensor& x, const at::Tensor& y) const {
    at::Tensor z = at::full_like(x, z0);
    for (int k = 0; k < 3; ++k) z = z + a[k] * at::sin(fx[k] * x + fy[k] * y + ph[k]);
    return z;
  }
};

inline Scene make_scene(const SceneOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Surface surface;
  for (int k = 0; k < 3; ++k) {
    surface.a[k] = o.surface_amplitude * (0.5 + 0.5 * std::abs(uni(rng)));
    surface.fx[k] = 1.5 * uni(rng);
    surface.fy[k] = 1.5 * uni(rng);
    surface.ph[k] = 3.0 * uni(rng);
  }
  const auto dopt = at::TensorOptions().dtype(at::kDouble);
  const int64_t n = o.frames, h = o.h, w = o.w;
  const double f = 0.9 * w, cx = (w - 1) / 2.0, cy = (h - 1) / 2.0;
  // Camera centres and small rotations; world→camera T = (−R·c, R).
  std::vector<at::Tensor> poses;
  for (int64_t i = 0; i < n; ++i) {
    const double c[3] = {o.spacing * i + 0.01 * uni(rng), 0.02 * uni(rng), 0.05 * uni(rng)};
    at::Tensor xi = at::zeros({6}, dopt);
    for (int k = 3; k < 6; ++k) xi[k] = 0.03 * uni(rng);
    const at::Tensor rot = fslam::geom::se3::exp(xi);  // (0, R)
    const at::Tensor centre = at::tensor({c[0], c[1], c[2]}, dopt);
    const at::Tensor t = -fslam::geom::se3::act(rot, centre);
    poses.push_back(at::cat({t, rot.narrow(0, 3, 4)}));
  }
  Scene s;
  s.poses = at::stack(poses).unsqueeze(0);
  s.intrinsics = at::tensor({f, f, cx, cy}, dopt).repeat({1, n, 1});
  // Ray-cast every pixel: p = c + t·dir with dir = Rᵀ(x_n, y_n, 1); the camera depth of p is t.
  const at::Tensor grid = fslam::geom::pixel_grid(h, w, dopt);
  const at::Tensor xn = (grid.select(-1, 0) - cx) / f, yn = (grid.select(-1, 1) - cy) / f;
  const at::Tensor ray_cam = at::stack({xn, yn, at::ones_like(xn)}, -1);  // [h, w, 3]
  std::vector<at::Tensor> disps;
  for (int64_t i = 0; i < n; ++i) {
    const at::Tensor cam_from_world = s.poses[0][i];
    const at::Tensor world_from_cam = fslam::geom::se3::inv(cam_from_world);
    const at::Tensor centre = world_from_cam.narrow(0, 0, 3);
    const at::Tensor rot_only = at::cat({at::zeros({3}, dopt), world_from_cam.narrow(0, 3, 4)});
    const at::Tensor dir = fslam::geom::se3::act(rot_only, ray_cam);  // [h, w, 3]
    at::Tensor t = (surface.z0 - centre[2]) / dir.select(-1, 2);
    for (int it = 0; it < 80; ++it) {
      const at::Tensor px = centre[0] + t * dir.select(-1, 0), py = centre[1] + t * dir.select(-1, 1);
      t = (surface(px, py) - centre[2]) / dir.select(-1, 2);
    }
    disps.push_back(1.0 / t);
  }
  s.disps = at::stack(disps).unsqueeze(0);
  std::tie(s.ii, s.jj) = make_graph(n, o.graph, o.band, o.seed + 17);
  const fslam::geom::EdgeProjection proj =
      fslam::geom::project_edges(s.poses, s.disps, s.intrinsics, s.ii, s.jj, false);
  s.target = proj.coords;
  s.valid = proj.valid;
  at::manual_seed(o.seed);
  const int64_t e = s.ii.size(0);
  // ω > 0 everywhere: the targets are exact even where the true projection leaves the image (a pixel that the
  // current state projects inside is then still pulled to the truth). With ω = 0 a pixel has only the geometry
  // term (weight 1 − ω̄ = 1), whose fixed-D_j linearisation leaves such pixels loosely determined.
  s.weight = 0.5 + 0.5 * at::rand({1, e, h, w, 2}, dopt);
  for (at::Tensor* t : {&s.poses, &s.disps, &s.intrinsics, &s.target, &s.weight}) *t = t->to(o.dtype);
  return s;
}

// Pixels whose true projection along at least one edge leaving their frame lands `margin` grid pixels inside the
// target image with ω > 0: the depths BA can recover from any nearby start.
inline at::Tensor observed_pixels(const Scene& s, double margin = 2.0) {
  const fslam::geom::EdgeProjection proj =
      fslam::geom::project_edges(s.poses, s.disps, s.intrinsics, s.ii, s.jj, false);
  const int64_t h = s.disps.size(2), w = s.disps.size(3);
  const at::Tensor x = proj.coords.select(-1, 0), y = proj.coords.select(-1, 1);
  const at::Tensor inner = proj.valid & (x >= margin) & (x <= w - 1 - margin) & (y >= margin) & (y <= h - 1 - margin) &
                           (s.weight.select(-1, 0) > 0);
  return at::zeros(s.disps.sizes(), s.disps.options()).index_add(1, s.ii, inner.to(s.disps.scalar_type())) > 0;
}

// Poses of frames ≥ fixed perturbed by ~trans_sigma (units) and ~rot_sigma (radians); the inverse depths of the
// observed pixels (observed_pixels) scaled by 1 ± U(lo, hi) with a random sign per pixel. Unobserved depths stay
// true: no residual can correct them, and the geometry term would spread their error to the observed ones.
inline std::pair<at::Tensor, at::Tensor> perturb(const Scene& s, int64_t fixed, uint64_t seed, double trans_sigma,
                                                 double rot_sigma, double lo, double hi) {
  at::manual_seed(seed);
  const int64_t n = s.poses.size(1);
  at::Tensor xi = at::zeros({1, n, 6}, s.poses.options());
  xi.narrow(-1, 0, 3).normal_(0.0, trans_sigma);
  xi.narrow(-1, 3, 3).normal_(0.0, rot_sigma);
  xi.narrow(1, 0, fixed).zero_();
  const at::Tensor poses = fslam::geom::se3::retr(s.poses, xi);
  const at::Tensor mag = lo + (hi - lo) * at::rand(s.disps.sizes(), s.disps.options());
  const at::Tensor sign = at::where(at::rand(s.disps.sizes(), s.disps.options()) < 0.5, -1.0, 1.0);
  const at::Tensor factor =
      at::where(observed_pixels(s), 1.0 + sign.to(s.disps.scalar_type()) * mag, at::ones_like(mag));
  return {poses, s.disps * factor};
}

// Max over frames of ‖translation‖ and ‖rotation‖ of log(T_est·T_true⁻¹).
inline std::pair<double, double> pose_error(const at::Tensor& est, const at::Tensor& truth) {
  const at::Tensor delta =
      fslam::geom::se3::log(fslam::geom::se3::mul(est.to(at::kDouble), fslam::geom::se3::inv(truth.to(at::kDouble))));
  return {delta.narrow(-1, 0, 3).norm(2, -1).max().item<double>(),
          delta.narrow(-1, 3, 3).norm(2, -1).max().item<double>()};
}

inline double disp_rel_error(const at::Tensor& est, const Scene& s, const at::Tensor& mask) {
  const at::Tensor rel = ((est - s.disps).abs() / s.disps).to(at::kDouble);
  return at::where(mask, rel, at::zeros_like(rel)).max().item<double>();
}

}  // namespace fslam::ba::testing
