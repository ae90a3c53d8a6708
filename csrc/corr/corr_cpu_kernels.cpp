#include "corr_cpu_kernels.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <vector>

#include "corr_window.h"

namespace fslam::corr::kernels {
namespace {

// Dot product and axpy with eight independent partial sums in a fixed order, so the compiler can vectorise them
// and the result does not depend on threads.
template <typename T>
inline T dot(const T* a, const T* b, int64_t n) {
  T s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int64_t c = 0;
  for (; c + 8 <= n; c += 8) {
    for (int k = 0; k < 8; ++k) s[k] += a[c + k] * b[c + k];
  }
  T t = ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
  for (; c < n; ++c) t += a[c] * b[c];
  return t;
}

template <typename T>
inline void axpy(T* y, T alpha, const T* x, int64_t n) {
  for (int64_t c = 0; c < n; ++c) y[c] += alpha * x[c];
}

// out[a, b] from the corner values v[i·K + j] (K = D + 1), written with stride `stride`.
template <typename T>
inline void combine(const T* v, const Window<T>& win, int64_t diameter, T* out, int64_t stride) {
  const int64_t K = diameter + 1;
  const T w00 = (T(1) - win.dx) * (T(1) - win.dy), w10 = win.dx * (T(1) - win.dy);
  const T w01 = (T(1) - win.dx) * win.dy, w11 = win.dx * win.dy;
  for (int64_t a = 0; a < diameter; ++a) {
    for (int64_t b = 0; b < diameter; ++b) {
      out[(a * diameter + b) * stride] =
          w00 * v[a * K + b] + w10 * v[(a + 1) * K + b] + w01 * v[a * K + b + 1] + w11 * v[(a + 1) * K + b + 1];
    }
  }
}

// d loss / d(x, y) from the corner values and the output gradients.
template <typename T>
inline void coord_grad(const T* v, const Window<T>& win, int64_t diameter, const T* go, int64_t stride, T* gx, T* gy) {
  const int64_t K = diameter + 1;
  T sx = 0, sy = 0;
  for (int64_t a = 0; a < diameter; ++a) {
    for (int64_t b = 0; b < diameter; ++b) {
      const T t = go[(a * diameter + b) * stride];
      const T v00 = v[a * K + b], v10 = v[(a + 1) * K + b], v01 = v[a * K + b + 1], v11 = v[(a + 1) * K + b + 1];
      sx += t * ((T(1) - win.dy) * (v10 - v00) + win.dy * (v11 - v01));
      sy += t * ((T(1) - win.dx) * (v01 - v00) + win.dx * (v11 - v10));
    }
  }
  *gx = sx;
  *gy = sy;
}

// Corner values of one volume slab [h2, w2].
template <typename T>
inline void gather(const T* slab, const Window<T>& win, int64_t K, int64_t h2, int64_t w2, T* v) {
  for (int64_t i = 0; i < K; ++i) {
    const int64_t x1 = win.x0 + i;
    for (int64_t j = 0; j < K; ++j) {
      const int64_t y1 = win.y0 + j;
      v[i * K + j] = inside(x1, y1, h2, w2) ? slab[y1 * w2 + x1] : T(0);
    }
  }
}

constexpr int64_t kPixelGrain = 32;

}  // namespace

template <typename T>
void lookup_forward_cpu(const T* volume, const T* coords, T* out, int64_t M, int64_t h, int64_t w, int64_t h2,
                        int64_t w2, int64_t radius, T coord_scale, int64_t out_stride) {
  const int64_t hw = h * w, D = 2 * radius + 1, K = D + 1, slab = h2 * w2;
  at::parallel_for(0, M * hw, kPixelGrain, [&](int64_t begin, int64_t end) {
    std::vector<T> v(K * K);
    for (int64_t pix = begin; pix < end; ++pix) {
      const int64_t n = pix / hw, p = pix % hw;
      const Window<T> win =
          make_window<T>(coords[2 * pix] * coord_scale, coords[2 * pix + 1] * coord_scale, radius, h2, w2);
      gather(volume + pix * slab, win, K, h2, w2, v.data());
      combine(v.data(), win, D, out + n * out_stride + p, hw);
    }
  });
}

template <typename T>
void lookup_backward_cpu(const T* volume, const T* coords, const T* grad_out, T* grad_volume, T* grad_coords, int64_t M,
                         int64_t h, int64_t w, int64_t h2, int64_t w2, int64_t radius, T coord_scale,
                         int64_t grad_out_stride, bool accumulate) {
  const int64_t hw = h * w, D = 2 * radius + 1, K = D + 1, slab = h2 * w2;
  at::parallel_for(0, M * hw, kPixelGrain, [&](int64_t begin, int64_t end) {
    std::vector<T> v(K * K);
    for (int64_t pix = begin; pix < end; ++pix) {
      const int64_t n = pix / hw, p = pix % hw;
      const Window<T> win =
          make_window<T>(coords[2 * pix] * coord_scale, coords[2 * pix + 1] * coord_scale, radius, h2, w2);
      const T* go = grad_out + n * grad_out_stride + p;
      if (grad_volume != nullptr) {
        T* g = grad_volume + pix * slab;
        std::fill(g, g + slab, T(0));
        for (int64_t i = 0; i < K; ++i) {
          for (int64_t j = 0; j < K; ++j) {
            const int64_t x1 = win.x0 + i, y1 = win.y0 + j;
            if (inside(x1, y1, h2, w2)) g[y1 * w2 + x1] = corner_grad<T>(go, hw, D, win.dx, win.dy, i, j);
          }
        }
      }
      if (grad_coords != nullptr) {
        gather(volume + pix * slab, win, K, h2, w2, v.data());
        T gx, gy;
        coord_grad(v.data(), win, D, go, hw, &gx, &gy);
        grad_coords[2 * pix] = (accumulate ? grad_coords[2 * pix] : T(0)) + coord_scale * gx;
        grad_coords[2 * pix + 1] = (accumulate ? grad_coords[2 * pix + 1] : T(0)) + coord_scale * gy;
      }
    }
  });
}

namespace {

struct LevelGeometry {
  int64_t h2, w2, offset;  // size and first packed pixel of the level
  double scale;            // 1 / 2^l: coordinates of level l = coords · scale
};

std::vector<LevelGeometry> level_geometry(const AltSizes& s) {
  std::vector<LevelGeometry> levels;
  int64_t offset = 0;
  for (int64_t l = 0; l < s.levels; ++l) {
    const int64_t h2 = s.h >> l, w2 = s.w >> l;
    levels.push_back({h2, w2, offset, 1.0 / static_cast<double>(int64_t{1} << l)});
    offset += h2 * w2;
  }
  return levels;
}

int64_t packed_pixels(const std::vector<LevelGeometry>& levels) {
  return levels.back().offset + levels.back().h2 * levels.back().w2;
}

// Edges grouped by frame, in increasing edge order.
std::vector<std::vector<int64_t>> edges_by_frame(const int64_t* frames, int64_t E, int64_t N) {
  std::vector<std::vector<int64_t>> out(N);
  for (int64_t e = 0; e < E; ++e) out[frames[e]].push_back(e);
  return out;
}

}  // namespace

template <typename T>
void alt_forward_cpu(const T* fmap1, const T* pooled, const T* coords, const int64_t* ii, const int64_t* jj, T* out,
                     const AltSizes& s) {
  const int64_t hw = s.h * s.w, D = 2 * s.radius + 1, K = D + 1, C = s.C;
  const std::vector<LevelGeometry> levels = level_geometry(s);
  const int64_t S = packed_pixels(levels);
  const T factor = static_cast<T>(s.factor);
  at::parallel_for(0, s.B * s.E * hw, kPixelGrain, [&](int64_t begin, int64_t end) {
    std::vector<T> v(K * K);
    for (int64_t pix = begin; pix < end; ++pix) {
      const int64_t b = pix / (s.E * hw), e = (pix / hw) % s.E, p = pix % hw;
      const T* f1 = fmap1 + ((b * s.N + ii[e]) * hw + p) * C;
      const T* f2 = pooled + (b * s.N + jj[e]) * S * C;
      T* o = out + (b * s.E + e) * s.levels * D * D * hw + p;
      for (int64_t l = 0; l < s.levels; ++l) {
        const LevelGeometry& lv = levels[l];
        const T scale = static_cast<T>(lv.scale);
        const Window<T> win =
            make_window<T>(coords[2 * pix] * scale, coords[2 * pix + 1] * scale, s.radius, lv.h2, lv.w2);
        for (int64_t i = 0; i < K; ++i) {
          const int64_t x1 = win.x0 + i;
          for (int64_t j = 0; j < K; ++j) {
            const int64_t y1 = win.y0 + j;
            v[i * K + j] =
                inside(x1, y1, lv.h2, lv.w2) ? factor * dot(f1, f2 + (lv.offset + y1 * lv.w2 + x1) * C, C) : T(0);
          }
        }
        combine(v.data(), win, D, o + l * D * D * hw, hw);
      }
    }
  });
}

template <typename T>
void alt_backward_cpu(const T* fmap1, const T* pooled, const T* coords, const int64_t* ii, const int64_t* jj,
                      const T* grad_out, T* grad_fmap1, T* grad_pooled, T* grad_coords, const AltSizes& s) {
  const int64_t hw = s.h * s.w, D = 2 * s.radius + 1, K = D + 1, C = s.C, DD = D * D;
  const std::vector<LevelGeometry> levels = level_geometry(s);
  const int64_t S = packed_pixels(levels);
  const T factor = static_cast<T>(s.factor);
  auto window_of = [&](int64_t pix, const LevelGeometry& lv) {
    const T scale = static_cast<T>(lv.scale);
    return make_window<T>(coords[2 * pix] * scale, coords[2 * pix + 1] * scale, s.radius, lv.h2, lv.w2);
  };
  // Output gradients of pixel pix at level l (stride hw).
  auto grad_of = [&](int64_t pix, int64_t l) {
    const int64_t be = pix / hw, p = pix % hw;
    return grad_out + (be * s.levels + l) * DD * hw + p;
  };

  // Coordinates: the bilinear derivative at every level, chained through coords · 2^-l; levels summed in order.
  if (grad_coords != nullptr) {
    at::parallel_for(0, s.B * s.E * hw, kPixelGrain, [&](int64_t begin, int64_t end) {
      std::vector<T> v(K * K);
      for (int64_t pix = begin; pix < end; ++pix) {
        const int64_t b = pix / (s.E * hw), e = (pix / hw) % s.E, p = pix % hw;
        const T* f1 = fmap1 + ((b * s.N + ii[e]) * hw + p) * C;
        const T* f2 = pooled + (b * s.N + jj[e]) * S * C;
        T gx_total = 0, gy_total = 0;
        for (int64_t l = 0; l < s.levels; ++l) {
          const LevelGeometry& lv = levels[l];
          const Window<T> win = window_of(pix, lv);
          for (int64_t i = 0; i < K; ++i) {
            for (int64_t j = 0; j < K; ++j) {
              const int64_t x1 = win.x0 + i, y1 = win.y0 + j;
              v[i * K + j] =
                  inside(x1, y1, lv.h2, lv.w2) ? factor * dot(f1, f2 + (lv.offset + y1 * lv.w2 + x1) * C, C) : T(0);
            }
          }
          T gx, gy;
          coord_grad(v.data(), win, D, grad_of(pix, l), hw, &gx, &gy);
          gx_total += gx * static_cast<T>(lv.scale);
          gy_total += gy * static_cast<T>(lv.scale);
        }
        grad_coords[2 * pix] = gx_total;
        grad_coords[2 * pix + 1] = gy_total;
      }
    });
  }

  // First map: pixel p of frame i gathers over the edges leaving i (edge order), levels in order.
  if (grad_fmap1 != nullptr) {
    const auto edges_from = edges_by_frame(ii, s.E, s.N);
    at::parallel_for(0, s.B * s.N * hw, kPixelGrain, [&](int64_t begin, int64_t end) {
      for (int64_t q = begin; q < end; ++q) {
        const int64_t b = q / (s.N * hw), i_frame = (q / hw) % s.N, p = q % hw;
        T* g1 = grad_fmap1 + q * C;
        std::fill(g1, g1 + C, T(0));
        for (const int64_t e : edges_from[i_frame]) {
          const int64_t pix = (b * s.E + e) * hw + p;
          const T* f2 = pooled + (b * s.N + jj[e]) * S * C;
          for (int64_t l = 0; l < s.levels; ++l) {
            const LevelGeometry& lv = levels[l];
            const Window<T> win = window_of(pix, lv);
            const T* go = grad_of(pix, l);
            for (int64_t i = 0; i < K; ++i) {
              for (int64_t j = 0; j < K; ++j) {
                const int64_t x1 = win.x0 + i, y1 = win.y0 + j;
                if (!inside(x1, y1, lv.h2, lv.w2)) continue;
                const T g = factor * corner_grad<T>(go, hw, D, win.dx, win.dy, i, j);
                axpy(g1, g, f2 + (lv.offset + y1 * lv.w2 + x1) * C, C);
              }
            }
          }
        }
      }
    });
  }

  // Second map: one task per (batch, frame j, level, row y2) scans the edges into j and their pixels in order.
  if (grad_pooled != nullptr) {
    const auto edges_to = edges_by_frame(jj, s.E, s.N);
    std::vector<std::pair<int64_t, int64_t>> rows;  // (level, row)
    for (int64_t l = 0; l < s.levels; ++l) {
      for (int64_t y = 0; y < levels[l].h2; ++y) rows.emplace_back(l, y);
    }
    const int64_t R = static_cast<int64_t>(rows.size());
    at::parallel_for(0, s.B * s.N * R, 1, [&](int64_t begin, int64_t end) {
      for (int64_t task = begin; task < end; ++task) {
        const int64_t b = task / (s.N * R), j_frame = (task / R) % s.N;
        const auto [l, y1] = rows[task % R];
        const LevelGeometry& lv = levels[l];
        T* g2_row = grad_pooled + ((b * s.N + j_frame) * S + lv.offset + y1 * lv.w2) * C;
        std::fill(g2_row, g2_row + lv.w2 * C, T(0));
        for (const int64_t e : edges_to[j_frame]) {
          const T* f1_frame = fmap1 + (b * s.N + ii[e]) * hw * C;
          for (int64_t p = 0; p < hw; ++p) {
            const int64_t pix = (b * s.E + e) * hw + p;
            const Window<T> win = window_of(pix, lv);
            const int64_t j = y1 - win.y0;
            if (j < 0 || j >= K) continue;
            const T* go = grad_of(pix, l);
            for (int64_t i = 0; i < K; ++i) {
              const int64_t x1 = win.x0 + i;
              if (x1 < 0 || x1 >= lv.w2) continue;
              const T g = factor * corner_grad<T>(go, hw, D, win.dx, win.dy, i, j);
              axpy(g2_row + x1 * C, g, f1_frame + p * C, C);
            }
          }
        }
      }
    });
  }
}

#define FSLAM_CORR_INSTANTIATE(T)                                                                                      \
  template void lookup_forward_cpu<T>(const T*, const T*, T*, int64_t, int64_t, int64_t, int64_t, int64_t, int64_t, T, \
                                      int64_t);                                                                        \
  template void lookup_backward_cpu<T>(const T*, const T*, const T*, T*, T*, int64_t, int64_t, int64_t, int64_t,       \
                                       int64_t, int64_t, T, int64_t, bool);                                            \
  template void alt_forward_cpu<T>(const T*, const T*, const T*, const int64_t*, const int64_t*, T*, const AltSizes&); \
  template void alt_backward_cpu<T>(const T*, const T*, const T*, const int64_t*, const int64_t*, const T*, T*, T*,    \
                                    T*, const AltSizes&);
FSLAM_CORR_INSTANTIATE(float)
FSLAM_CORR_INSTANTIATE(double)
#undef FSLAM_CORR_INSTANTIATE

}  // namespace fslam::corr::kernels
