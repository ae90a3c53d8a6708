// The bilinear window shared by the CPU and CUDA kernels (host/device, no LibTorch).
//
// A lookup at (x, y) with radius r reads the (2r+2)² integer corners (x0 + i, y0 + j), i, j ∈ [0, 2r+1], with
// x0 = floor(x) − r, y0 = floor(y) − r, and output channel (a, b) ∈ [0, 2r]² (a: x-offset, b: y-offset) is
//   out[a, b] = (1−dx)(1−dy)·v[a, b] + dx(1−dy)·v[a+1, b] + (1−dx)dy·v[a, b+1] + dx·dy·v[a+1, b+1],
// dx = x − floor(x), dy = y − floor(y); corners outside [0, w2) × [0, h2) read 0. Non-finite coordinates read
// nothing (all corners outside), and far-away coordinates are clamped before the integer conversion (their
// corners are all outside anyway), so no input is undefined behaviour.
#pragma once

#include <cmath>
#include <cstdint>

#if defined(__CUDACC__)
#define FSLAM_HD __host__ __device__ __forceinline__
#else
#define FSLAM_HD inline
#endif

namespace fslam::corr::kernels {

// Sizes of the memory-efficient lookup. Level l of the second map is (h >> l) × (w >> l), stored channels-last and
// packed: pooled [B, N, S, C], S = Σ_l (h >> l)(w >> l), level l starting at pixel Σ_{k<l} (h >> k)(w >> k).
struct AltSizes {
  int64_t B, N, E, C, h, w, levels, radius;
  double factor;
};

template <typename A>
struct Window {
  int64_t x0 = 0, y0 = 0;  // first corner
  A dx = 0, dy = 0;        // fractional parts
};

template <typename A>
FSLAM_HD Window<A> make_window(A x, A y, int64_t radius, int64_t h2, int64_t w2) {
  using std::floor;
  using std::isfinite;
  Window<A> win;
  if (!(isfinite(x) && isfinite(y))) {
    win.x0 = w2 + 1;  // every corner outside
    win.y0 = h2 + 1;
    return win;
  }
  const A fx = floor(x), fy = floor(y);
  win.dx = x - fx;
  win.dy = y - fy;
  // Clamp to a range where every corner is outside but the conversion is defined.
  const A lo_x = A(-(radius + 4)), hi_x = A(w2 + radius + 4);
  const A lo_y = A(-(radius + 4)), hi_y = A(h2 + radius + 4);
  win.x0 = static_cast<int64_t>(fx < lo_x ? lo_x : (fx > hi_x ? hi_x : fx)) - radius;
  win.y0 = static_cast<int64_t>(fy < lo_y ? lo_y : (fy > hi_y ? hi_y : fy)) - radius;
  return win;
}

FSLAM_HD bool inside(int64_t x, int64_t y, int64_t h2, int64_t w2) {
  return x >= 0 && x < w2 && y >= 0 && y < h2;
}

// Gradient of the loss w.r.t. corner value v[i, j], from the output gradients go[(a·D + b)·stride], D = 2r+1.
template <typename A, typename G>
FSLAM_HD A corner_grad(const G* go, int64_t stride, int64_t diameter, A dx, A dy, int64_t i, int64_t j) {
  A g = 0;
  for (int64_t a = i - 1; a <= i; ++a) {
    if (a < 0 || a >= diameter) continue;
    const A wx = (a == i) ? (A(1) - dx) : dx;
    for (int64_t b = j - 1; b <= j; ++b) {
      if (b < 0 || b >= diameter) continue;
      const A wy = (b == j) ? (A(1) - dy) : dy;
      g += wx * wy * A(go[(a * diameter + b) * stride]);
    }
  }
  return g;
}

}  // namespace fslam::corr::kernels
