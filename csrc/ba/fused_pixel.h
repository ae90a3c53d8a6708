// The per-(edge, pixel) work of the fused BA implementation, shared by the CPU loops (ba_dispatch.cpp) and the CUDA
// kernels (ba_cuda_kernels.cu): plain C++ on raw pointers (no LibTorch), float64 arithmetic, compiled for the host
// and, by nvcc, for the device. The drivers only map threads to indices, so the CUDA kernels compute what the CPU
// tests check, expression for expression.
//
// The residuals, Jacobians and weights are those of the ATen composite `linearize` (residuals.h); the per-pixel
// terms of the normal equations those of `assemble_torch` (system_assembly.h).
#pragma once

#include <cmath>
#include <cstdint>

#if defined(__CUDACC__)
#define FSLAM_BA_HD __host__ __device__ inline
#else
#define FSLAM_BA_HD inline
#endif

// Unrolls a loop of constant trip count in the device code, so that the arrays it indexes (the CUDA kernels' 36
// accumulators) stay in registers instead of local memory. The host code is left as it is (the CPU results do not
// change; g++ would warn about the pragma).
#if defined(__CUDA_ARCH__)
#define FSLAM_BA_UNROLL _Pragma("unroll")
#else
#define FSLAM_BA_UNROLL
#endif

namespace fslam::ba::fused {

constexpr int kDim = 6;

// One edge (i → j) of one batch element at the linearisation point (trivially copyable: uploaded as bytes).
struct EdgeGeometry {
  double r_ji[9], r_ij[9];  // row-major rotations of T_ji = T_j·T_i⁻¹ and T_ij = T_ji⁻¹
  double t_ji[3], t_ij[3];
  double adj_ji[36], adj_ij[36];  // Adj(T) = [[R, hat(t)·R], [0, R]]
  double k_i[4], k_j[4];          // fx, fy, cx, cy of frames i and j
  int64_t i, j;
  int64_t batch;
};

struct PixelConstants {
  int64_t edges, frames, h, w;
  int64_t rows;  // 2 (flow) or 4 (flow, geometry)
  double weight_scale;
  double tau2;       // geometry gate τ²
  double min_depth;  // geom::kMinDepth
};

// Pointers of one linearisation ([B·E·hw] pixels; see residuals.h Linearization). Geometry pointers are null
// without the geometry term.
template <typename T>
struct LinearizationData {
  const T* disps;   // [B, N, hw]
  const T* target;  // [B, E, hw, 2]
  const T* weight;  // [B, E, hw, 2]
  T* residual;      // [B, E, hw, R]
  T* row_weight;    // [B, E, hw, R]
  T* jac_pose_i;    // [B, E, hw, R, 6]
  T* jac_pose_j;
  T* jac_disp;       // [B, E, hw, R]
  bool* flow_valid;  // [B, E, hw]
  // Flow pass output, geometry pass input: some valid flow row with ω > 0 at this pixel [B, E, hw].
  unsigned char* row_support;
  const unsigned char* frame_support;  // [B, N, hw]: OR of row_support over the edges leaving each frame
  bool* geometry_active;
  T* jac_sample;          // [B, E, hw, 2]
  int64_t* corner_index;  // [B, E, hw, 4]
  T* corner_weight;       // [B, E, hw, 4]
};

// Where one pixel's rows go: the linearisation's arrays at that pixel (rows_at: linearize_fused) or one pixel's
// scratch (the CPU's direct assembly, fused_direct_cpu.cpp). The geometry pointers are null without the geometry term.
template <typename T>
struct PixelRows {
  T* residual;    // [R]
  T* row_weight;  // [R]
  T* jac_pose_i;  // [R, 6]
  T* jac_pose_j;
  T* jac_disp;  // [R]
  bool* flow_valid;
  unsigned char* row_support;
  bool* geometry_active;
  T* jac_sample;          // [2]
  int64_t* corner_index;  // [4]
  T* corner_weight;       // [4]
};

template <typename T>
FSLAM_BA_HD PixelRows<T> rows_at(const LinearizationData<T>& data, int64_t idx, int64_t rows) {
  const bool geometry = data.jac_sample != nullptr;
  return {data.residual + idx * rows,
          data.row_weight + idx * rows,
          data.jac_pose_i + idx * rows * 6,
          data.jac_pose_j + idx * rows * 6,
          data.jac_disp + idx * rows,
          data.flow_valid + idx,
          data.row_support + idx,
          geometry ? data.geometry_active + idx : nullptr,
          geometry ? data.jac_sample + idx * 2 : nullptr,
          geometry ? data.corner_index + idx * 4 : nullptr,
          geometry ? data.corner_weight + idx * 4 : nullptr};
}

FSLAM_BA_HD bool finite(double x) {
#if defined(__CUDA_ARCH__)
  return isfinite(x);
#else
  return std::isfinite(x);
#endif
}

// ∂π/∂X (2×3) with the convention of geom::project_edges (Z clamped away from 0).
FSLAM_BA_HD void projection_jacobian(const double* k, const double* p, double out[6]) {
  const double z = ::fabs(p[2]) < 1e-6 ? 1e-6 : p[2];
  const double iz = 1.0 / z;
  out[0] = k[0] * iz;
  out[1] = 0.0;
  out[2] = -k[0] * p[0] * iz * iz;
  out[3] = 0.0;
  out[4] = k[1] * iz;
  out[5] = -k[1] * p[1] * iz * iz;
}

FSLAM_BA_HD void project(const double* k, const double* p, double& u, double& v) {
  const double z = ::fabs(p[2]) < 1e-6 ? (p[2] < 0 ? -1e-6 : 1e-6) : p[2];
  u = k[0] * p[0] / z + k[2];
  v = k[1] * p[1] / z + k[3];
}

// J (2×6) = A (2×3) · [s·I, −hat(P)] (3×6).
FSLAM_BA_HD void point_jacobian(const double a[6], double s, const double* p, double j[12]) {
  for (int row = 0; row < 2; ++row) {
    const double* ar = a + row * 3;
    j[row * 6 + 0] = ar[0] * s;
    j[row * 6 + 1] = ar[1] * s;
    j[row * 6 + 2] = ar[2] * s;
    // −hat(P) = [[0, P_z, −P_y], [−P_z, 0, P_x], [P_y, −P_x, 0]]
    j[row * 6 + 3] = -ar[1] * p[2] + ar[2] * p[1];
    j[row * 6 + 4] = ar[0] * p[2] - ar[2] * p[0];
    j[row * 6 + 5] = -ar[0] * p[1] + ar[1] * p[0];
  }
}

// out (2×6) = j (2×6) · m (6×6).
FSLAM_BA_HD void times6(const double j[12], const double* m, double out[12]) {
  for (int row = 0; row < 2; ++row) {
    for (int col = 0; col < 6; ++col) {
      double sum = 0.0;
      for (int k = 0; k < 6; ++k) sum += j[row * 6 + k] * m[k * 6 + col];
      out[row * 6 + col] = sum;
    }
  }
}

// The forward projection of pixel (x, y) of frame i with inverse depth d into frame j, and (add_jacobians) its
// Jacobians. Each pass computes the Jacobians only for the rows that use them: a row of weight 0 adds nothing to
// the normal equations, and with a classical flow most rows have it (the texture gate, occlusions: 83 % of the
// pixel-edges of fslam synth seed 43 carry no flow weight, and their frames' geometry rows then lack support).
struct FlowPixel {
  double u, v;
  bool in_front;    // in front of camera j (Z > min_depth) and finite: the flow rows count (DROID-SLAM)
  bool inside;      // and inside frame j: the geometry rows can sample D_j
  double point[3];  // in camera j, homogeneous with the inverse depth d: R_ji·ray + t_ji·d
  double d;
  double ji[12];   // ∂u_j/∂ξ_i (add_jacobians)
  double jj[12];   // ∂u_j/∂ξ_j
  double jd[2];    // ∂u_j/∂d_i
  bool jacobians;  // ji, jj and jd computed
};

FSLAM_BA_HD FlowPixel project_pixel(const EdgeGeometry& g, int64_t x, int64_t y, double d, const PixelConstants& c) {
  FlowPixel f;
  const double ray[3] = {(x - g.k_i[2]) / g.k_i[0], (y - g.k_i[3]) / g.k_i[1], 1.0};
  for (int r = 0; r < 3; ++r) {
    f.point[r] = g.r_ji[r * 3] * ray[0] + g.r_ji[r * 3 + 1] * ray[1] + g.r_ji[r * 3 + 2] + g.t_ji[r] * d;
  }
  f.d = d;
  f.jacobians = false;
  project(g.k_j, f.point, f.u, f.v);
  f.in_front = f.point[2] > c.min_depth && finite(f.u) && finite(f.v);
  f.inside = f.in_front && f.u >= 0 && f.u <= c.w - 1 && f.v >= 0 && f.v <= c.h - 1;
  return f;
}

FSLAM_BA_HD void add_jacobians(const EdgeGeometry& g, FlowPixel& f) {
  double a[6];
  projection_jacobian(g.k_j, f.point, a);
  point_jacobian(a, f.d, f.point, f.jj);
  times6(f.jj, g.adj_ji, f.ji);
  for (double& value : f.ji) value = -value;
  f.jd[0] = a[0] * g.t_ji[0] + a[1] * g.t_ji[1] + a[2] * g.t_ji[2];
  f.jd[1] = a[3] * g.t_ji[0] + a[4] * g.t_ji[1] + a[5] * g.t_ji[2];
  f.jacobians = true;
}

// The projection of pixel `idx` = (b·E + e)·hw + p of the edge's frame i.
template <typename T>
FSLAM_BA_HD FlowPixel project_pixel_at(const EdgeGeometry& g, int64_t idx, const PixelConstants& c,
                                       const LinearizationData<T>& data) {
  const int64_t hw = c.h * c.w;
  const int64_t p = idx % hw;
  const double d = static_cast<double>(data.disps[(g.batch * c.frames + g.i) * hw + p]);
  return project_pixel(g, p % c.w, p / c.w, d, c);
}

// The flow rows' validity at pixel `idx` with its projection f: in front of camera j with a finite target, and
// the confidences ω (non-finite counted as 0). `support`: valid with some ω > 0 (row_support).
struct FlowRowFlags {
  bool valid, support;
  double target[2], om[2];
};

// The confidence ω of component k of pixel `idx`'s flow (a non-finite one counts as 0).
template <typename T>
FSLAM_BA_HD double flow_confidence(const LinearizationData<T>& data, int64_t idx, int k) {
  const double o = static_cast<double>(data.weight[idx * 2 + k]);
  return finite(o) ? o : 0.0;
}

template <typename T>
FSLAM_BA_HD FlowRowFlags flow_row_flags(const FlowPixel& f, int64_t idx, const LinearizationData<T>& data) {
  FlowRowFlags flags;
  flags.target[0] = static_cast<double>(data.target[idx * 2]);
  flags.target[1] = static_cast<double>(data.target[idx * 2 + 1]);
  flags.valid = f.in_front && finite(flags.target[0]) && finite(flags.target[1]);
  for (int k = 0; k < 2; ++k) flags.om[k] = flow_confidence(data, idx, k);
  flags.support = flags.valid && (flags.om[0] + flags.om[1] > 0);
  return flags;
}

// row_support of pixel `idx` (flow_row_flags' `support`), projecting the pixel only where it has some ω > 0: most
// pixel-edges of a classical flow have none.
template <typename T>
FSLAM_BA_HD bool flow_row_supported(const EdgeGeometry& g, int64_t idx, const PixelConstants& c,
                                    const LinearizationData<T>& data) {
  double om = 0.0;
  for (int k = 0; k < 2; ++k) om += flow_confidence(data, idx, k);
  return om > 0 && flow_row_flags(project_pixel_at(g, idx, c, data), idx, data).support;
}

// The flow rows (0, 1) of pixel `idx` with its projection f (project_pixel_at), and its row_support, into `out`.
// Rows that are not valid, or whose ω are both 0, get zero Jacobians (not computed).
template <typename T>
FSLAM_BA_HD void linearize_flow_pixel(const EdgeGeometry& g, FlowPixel& f, int64_t idx, const PixelConstants& c,
                                      const LinearizationData<T>& data, const PixelRows<T>& out) {
  const FlowRowFlags flags = flow_row_flags(f, idx, data);
  const bool valid = flags.valid;
  *out.flow_valid = valid;
  *out.row_support = flags.support;
  const bool weighted = valid && (flags.om[0] != 0.0 || flags.om[1] != 0.0);
  if (weighted) add_jacobians(g, f);
  const double res[2] = {flags.target[0] - f.u, flags.target[1] - f.v};
  for (int k = 0; k < 2; ++k) {
    out.residual[k] = static_cast<T>(valid ? res[k] : 0.0);
    out.row_weight[k] = static_cast<T>(valid ? c.weight_scale * flags.om[k] : 0.0);
    for (int l = 0; l < kDim; ++l) {
      out.jac_pose_i[k * kDim + l] = static_cast<T>(weighted ? f.ji[k * kDim + l] : 0.0);
      out.jac_pose_j[k * kDim + l] = static_cast<T>(weighted ? f.jj[k * kDim + l] : 0.0);
    }
    out.jac_disp[k] = static_cast<T>(weighted ? f.jd[k] : 0.0);
  }
}

FSLAM_BA_HD int64_t clamp_index(int64_t v, int64_t hi) {
  return v < 0 ? 0 : (v > hi ? hi : v);
}

// The geometry rows (2, 3) of pixel `idx` with its projection f, after every flow row (it reads frame_support of
// frame j), into `out` (whose rows are the pixel's four).
template <typename T>
FSLAM_BA_HD void linearize_geometry_pixel(const EdgeGeometry& g, FlowPixel& f, int64_t idx, const PixelConstants& c,
                                          const LinearizationData<T>& data, const PixelRows<T>& out) {
  const int64_t hw = c.h * c.w, h = c.h, w = c.w;
  const int64_t p = idx % hw, x = p % w, y = p / w;
  const T* d_j = data.disps + (g.batch * c.frames + g.j) * hw;
  const unsigned char* sup_j = data.frame_support + (g.batch * c.frames + g.j) * hw;
  const double u = f.u, v = f.v;
  bool active = f.inside;
  double s = 0.0, sx = 0.0, sy = 0.0;
  int64_t corner[4] = {0, 0, 0, 0};
  double cw[4] = {0, 0, 0, 0};
  if (active) {
    const double x0 = ::floor(u), y0 = ::floor(v);
    const double wx = u - x0, wy = v - y0;
    const int64_t ix = static_cast<int64_t>(x0), iy = static_cast<int64_t>(y0);
    double val[4];
    double sup_sum = 0.0;
    const int64_t cx[4] = {ix, ix + 1, ix, ix + 1}, cy[4] = {iy, iy, iy + 1, iy + 1};
    cw[0] = (1 - wx) * (1 - wy);
    cw[1] = wx * (1 - wy);
    cw[2] = (1 - wx) * wy;
    cw[3] = wx * wy;
    for (int k = 0; k < 4; ++k) {
      corner[k] = clamp_index(cy[k], h - 1) * w + clamp_index(cx[k], w - 1);
      const bool inside = cx[k] >= 0 && cx[k] <= w - 1 && cy[k] >= 0 && cy[k] <= h - 1;
      val[k] = inside ? static_cast<double>(d_j[cy[k] * w + cx[k]]) : 0.0;
      const double su = inside ? static_cast<double>(sup_j[cy[k] * w + cx[k]]) : 0.0;
      sup_sum += cw[k] * su;
    }
    s = cw[0] * val[0] + cw[1] * val[1] + cw[2] * val[2] + cw[3] * val[3];
    sx = (1 - wy) * (val[1] - val[0]) + wy * (val[3] - val[2]);
    sy = (1 - wx) * (val[2] - val[0]) + wx * (val[3] - val[1]);
    active = sup_sum > 1.0 - 1e-6 && finite(s);
  }
  double jig[12] = {0}, jjg[12] = {0}, jdg[2] = {0, 0}, jsg[2] = {0, 0}, res[2] = {0, 0};
  if (active) {
    const double q[3] = {(u - g.k_j[2]) / g.k_j[0], (v - g.k_j[3]) / g.k_j[1], 1.0};
    double yp[3];
    for (int r = 0; r < 3; ++r) {
      yp[r] = g.r_ij[r * 3] * q[0] + g.r_ij[r * 3 + 1] * q[1] + g.r_ij[r * 3 + 2] + g.t_ij[r] * s;
    }
    double ub, vb;
    project(g.k_i, yp, ub, vb);
    res[0] = x - ub;
    res[1] = y - vb;
    active = yp[2] > c.min_depth && finite(ub) && finite(vb) && res[0] * res[0] + res[1] * res[1] < c.tau2;
    if (active) {
      if (!f.jacobians) add_jacobians(g, f);
      double a[6], ab[12], abj[12];
      projection_jacobian(g.k_i, yp, a);
      point_jacobian(a, s, yp, ab);
      times6(ab, g.adj_ij, abj);
      // G = R_ij[:, :2]·diag(1/fx_j, 1/fy_j) + t_ij·∇ᵀ (3×2); AG = A·G (2×2).
      double gm[6];
      for (int r = 0; r < 3; ++r) {
        gm[r * 2] = g.r_ij[r * 3] / g.k_j[0] + g.t_ij[r] * sx;
        gm[r * 2 + 1] = g.r_ij[r * 3 + 1] / g.k_j[1] + g.t_ij[r] * sy;
      }
      double ag[4];
      for (int r = 0; r < 2; ++r) {
        for (int k = 0; k < 2; ++k) {
          ag[r * 2 + k] = a[r * 3] * gm[k] + a[r * 3 + 1] * gm[2 + k] + a[r * 3 + 2] * gm[4 + k];
        }
      }
      for (int r = 0; r < 2; ++r) {
        for (int k = 0; k < kDim; ++k) {
          jig[r * 6 + k] = ab[r * 6 + k] + ag[r * 2] * f.ji[k] + ag[r * 2 + 1] * f.ji[6 + k];
          jjg[r * 6 + k] = -abj[r * 6 + k] + ag[r * 2] * f.jj[k] + ag[r * 2 + 1] * f.jj[6 + k];
        }
        jdg[r] = ag[r * 2] * f.jd[0] + ag[r * 2 + 1] * f.jd[1];
        // ∂u_back/∂s = A·t_ij.
        jsg[r] = a[r * 3] * g.t_ij[0] + a[r * 3 + 1] * g.t_ij[1] + a[r * 3 + 2] * g.t_ij[2];
      }
    }
  }
  *out.geometry_active = active;
  double om = 0.0;
  for (int k = 0; k < 2; ++k) om += flow_confidence(data, idx, k);
  double wg = c.weight_scale * (1.0 - 0.5 * om);
  wg = wg > 0.0 ? wg : 0.0;
  for (int k = 0; k < 2; ++k) {
    const int64_t row = 2 + k;
    out.residual[row] = static_cast<T>(active ? res[k] : 0.0);
    out.row_weight[row] = static_cast<T>(active ? wg : 0.0);
    for (int l = 0; l < kDim; ++l) {
      out.jac_pose_i[row * kDim + l] = static_cast<T>(jig[k * kDim + l]);
      out.jac_pose_j[row * kDim + l] = static_cast<T>(jjg[k * kDim + l]);
    }
    out.jac_disp[row] = static_cast<T>(jdg[k]);
    out.jac_sample[k] = static_cast<T>(jsg[k]);
  }
  for (int k = 0; k < 4; ++k) {
    out.corner_index[k] = active ? corner[k] : 0;
    out.corner_weight[k] = static_cast<T>(active ? cw[k] : 0.0);
  }
}

// Pointers of the per-pixel terms of the normal equations ([B·E] edges × hw pixels, float64; system_assembly.h).
// The geometry pointers are null without the geometry term.
template <typename T>
struct PixelTermData {
  const T* residual;  // the linearisation's [B·E, hw, R] rows
  const T* weight;
  const T* jac_pose_i;
  const T* jac_pose_j;
  const T* jac_disp;
  const T* jac_sample;  // [B·E, hw, 2] ∂prediction/∂s of the geometry rows
  double* e_blocks;     // [B·E, 2, 6, hw]: Σ_rows J_ξiᵀ·W·J_d, Σ_rows J_ξjᵀ·W·J_d
  double* c;            // [B·E, hw]: Σ W·J_d²
  double* w;            // [B·E, hw]: Σ J_d·W·r
  double* e_sample;     // [B·E, 2, hw, 6]: J_ξiᵀ·W·J_s, J_ξjᵀ·W·J_s (the geometry rows)
  double* c_sample;     // [B·E, hw]: W·J_s²
  double* w_sample;     // [B·E, hw]: J_s·W·r
};

// One pixel's terms of the normal equations, from its rows (residual, weight, jac_disp [R], jac_pose_i and jac_pose_j
// [R, 6], jac_sample [2] or null without the geometry term), rows with weight 0 skipped, in row order.
struct PixelTerms {
  double ei[kDim], ej[kDim];    // Σ_rows J_ξiᵀ·W·J_d, Σ_rows J_ξjᵀ·W·J_d
  double c, wz;                 // Σ W·J_d² (with the sample's diagonal share), Σ J_d·W·r
  double esi[kDim], esj[kDim];  // the geometry rows: J_ξiᵀ·W·J_s, J_ξjᵀ·W·J_s
  double cs, wsr;               // W·J_s² (with the own depth's share), J_s·W·r
};

template <typename T>
FSLAM_BA_HD PixelTerms pixel_terms_of(const T* residual, const T* weight, const T* jac_pose_i, const T* jac_pose_j,
                                      const T* jac_disp, const T* jac_sample, int64_t rows) {
  const int64_t first_geometry_row = jac_sample != nullptr ? rows - 2 : rows;
  PixelTerms t{};
  for (int64_t row = 0; row < rows; ++row) {
    const double w = static_cast<double>(weight[row]);
    if (w == 0.0) continue;
    const double res = static_cast<double>(residual[row]);
    const double d = static_cast<double>(jac_disp[row]);
    const T* a = jac_pose_i + row * kDim;
    const T* b = jac_pose_j + row * kDim;
    const double sample = row >= first_geometry_row ? static_cast<double>(jac_sample[row - first_geometry_row]) : 0.0;
    for (int k = 0; k < kDim; ++k) {
      const double wa = w * static_cast<double>(a[k]);
      const double wb = w * static_cast<double>(b[k]);
      t.ei[k] += wa * d;
      t.ej[k] += wb * d;
      if (row >= first_geometry_row) {
        t.esi[k] += wa * sample;
        t.esj[k] += wb * sample;
      }
    }
    // With a sample (geometry rows) the row's depth Jacobian is a = (d, c_k·s): the diagonal w·|a_k|·‖a‖₁ ⪰ w·a·aᵀ
    // keeps the approximate Hessian positive semi-definite without the own–sample cross terms.
    t.c += w * ::fabs(d) * (::fabs(d) + ::fabs(sample));
    t.wz += w * d * res;
    if (row >= first_geometry_row) {
      t.cs += w * ::fabs(sample) * (::fabs(d) + ::fabs(sample));
      t.wsr += w * sample * res;
    }
  }
  return t;
}

// Writes pixel p of edge be's terms into `data`'s per-pixel outputs.
template <typename T>
FSLAM_BA_HD void store_pixel_terms(int64_t be, int64_t p, int64_t hw, const PixelTerms& t,
                                   const PixelTermData<T>& data) {
  double* e_i = data.e_blocks + be * 2 * kDim * hw;
  double* e_j = e_i + kDim * hw;
  for (int k = 0; k < kDim; ++k) {
    e_i[k * hw + p] = t.ei[k];
    e_j[k * hw + p] = t.ej[k];
  }
  data.c[be * hw + p] = t.c;
  data.w[be * hw + p] = t.wz;
  if (data.e_sample != nullptr) {
    for (int k = 0; k < kDim; ++k) {
      data.e_sample[(be * 2 * hw + p) * kDim + k] = t.esi[k];
      data.e_sample[((be * 2 + 1) * hw + p) * kDim + k] = t.esj[k];
    }
    data.c_sample[be * hw + p] = t.cs;
    data.w_sample[be * hw + p] = t.wsr;
  }
}

// The per-pixel terms of pixel p of edge be, from the linearisation's rows.
template <typename T>
FSLAM_BA_HD void pixel_terms(int64_t be, int64_t p, int64_t hw, int64_t rows, const PixelTermData<T>& data) {
  const int64_t pixel = be * hw + p, base = pixel * rows;
  const PixelTerms t =
      pixel_terms_of(data.residual + base, data.weight + base, data.jac_pose_i + base * kDim,
                     data.jac_pose_j + base * kDim, data.jac_disp + base,
                     data.jac_sample != nullptr ? data.jac_sample + pixel * 2 : static_cast<const T*>(nullptr), rows);
  store_pixel_terms(be, p, hw, t, data);
}

// One of the four groups of an edge's sums over the rows of pixel p, into acc[36] (the CUDA kernel: one thread block
// per edge and group keeps 36 accumulators per thread in registers; the CPU's are edge_terms_cpu.h): group 0, 1, 2: the
// h blocks ii, ij, jj; 3: v.
template <typename T>
FSLAM_BA_HD void accumulate_hessian_group(int group, int64_t be, int64_t p, int64_t hw, int64_t rows,
                                          const PixelTermData<T>& data, double acc[36]) {
  const int64_t base = (be * hw + p) * rows;
  for (int64_t row = 0; row < rows; ++row) {
    const double weight = static_cast<double>(data.weight[base + row]);
    if (weight == 0.0) continue;
    const T* a = data.jac_pose_i + (base + row) * kDim;
    const T* b = data.jac_pose_j + (base + row) * kDim;
    if (group == 3) {
      const double res = static_cast<double>(data.residual[base + row]);
      FSLAM_BA_UNROLL
      for (int k = 0; k < kDim; ++k) {
        acc[k] += weight * static_cast<double>(a[k]) * res;
        acc[kDim + k] += weight * static_cast<double>(b[k]) * res;
      }
      continue;
    }
    const T* left = group == 2 ? b : a;
    const T* right = group == 0 ? a : b;
    FSLAM_BA_UNROLL
    for (int k = 0; k < kDim; ++k) {
      const double wl = weight * static_cast<double>(left[k]);
      FSLAM_BA_UNROLL
      for (int l = 0; l < kDim; ++l) acc[k * kDim + l] += wl * static_cast<double>(right[l]);
    }
  }
}

}  // namespace fslam::ba::fused
