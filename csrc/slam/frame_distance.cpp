#include "fslam/slam/frame_distance.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>

#include "fslam/slam/host_sync.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

// frame_distance_kernel's MIN_DEPTH (src/droid_kernels.cu: 0.25; the Python projective ops use 0.2).
constexpr double kMinDepth = 0.25;
// A pair whose in-front weight falls below this share of the total is "far" (frame_distance_kernel).
constexpr double kMinValidShare = 0.75;
// Pixels per parallel task: one pair at 30x40 takes a few microseconds, less than waking a thread.
constexpr int64_t kPixelsPerTask = 16384;

// The map's tensors on the host in float64, read in one go: poses [N, 7] (t, q_xyzw), intrinsics [N, 4] and
// inverse depths [N, h, w].
struct HostMap {
  at::Tensor packed;
  const double* poses;
  const double* intrinsics;
  const double* disps;
};

HostMap read_map(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics) {
  const at::Tensor packed =
      read_to_host(at::cat({poses.reshape(-1).to(at::kDouble), intrinsics.reshape(-1).to(at::kDouble),
                            disps.reshape(-1).to(at::kDouble)}),
                   at::kDouble);
  const double* base = packed.data_ptr<double>();
  const int64_t n = poses.size(0);
  return {packed, base, base + 7 * n, base + 11 * n};
}

// T_ij = T_j · T_i⁻¹ as R = R_j·R_iᵀ and t = t_j − R·t_i.
struct Relative {
  double r[3][3];
  double t[3];
};

void rotation_matrix(const double* q, double r[3][3]) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  r[0][0] = 1 - 2 * (y * y + z * z), r[0][1] = 2 * (x * y - z * w), r[0][2] = 2 * (x * z + y * w);
  r[1][0] = 2 * (x * y + z * w), r[1][1] = 1 - 2 * (x * x + z * z), r[1][2] = 2 * (y * z - x * w);
  r[2][0] = 2 * (x * z - y * w), r[2][1] = 2 * (y * z + x * w), r[2][2] = 1 - 2 * (x * x + y * y);
}

Relative relative_pose(const double* pose_i, const double* pose_j) {
  double ri[3][3], rj[3][3];
  rotation_matrix(pose_i + 3, ri);
  rotation_matrix(pose_j + 3, rj);
  Relative ij{};
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      for (int c = 0; c < 3; ++c) ij.r[a][b] += rj[a][c] * ri[b][c];
    }
  }
  for (int a = 0; a < 3; ++a) {
    ij.t[a] = pose_j[a];
    for (int b = 0; b < 3; ++b) ij.t[a] -= ij.r[a][b] * pose_i[b];
  }
  return ij;
}

// d(i, j) over every grid pixel of i (frame_distance.h).
double directed_distance(const HostMap& map, int64_t i, int64_t j, int64_t h, int64_t w, double beta) {
  const Relative g = relative_pose(map.poses + 7 * i, map.poses + 7 * j);
  const double* k = map.intrinsics + 4 * i;
  const double fx = k[0], fy = k[1], cx = k[2], cy = k[3];
  const double* disp = map.disps + i * h * w;
  // Σ‖F‖ and the count of in-front points, for the full motion and for the translation alone.
  double full_sum = 0, full_count = 0, translation_sum = 0, translation_count = 0;
  auto flow = [&](double x, double y, double z, double u, double v) {
    const double du = fx * x / z + cx - u, dv = fy * y / z + cy - v;
    return std::sqrt(du * du + dv * dv);
  };
  // A flow of weight 0 is not computed (the reach test asks for β = 1).
  const bool use_full = beta != 0.0, use_translation = beta != 1.0;
  for (int64_t row = 0; row < h; ++row) {
    const double v = static_cast<double>(row), y = (v - cy) / fy;
    for (int64_t col = 0; col < w; ++col) {
      const double u = static_cast<double>(col), x = (u - cx) / fx, d = disp[row * w + col];
      const double fz = g.r[2][0] * x + g.r[2][1] * y + g.r[2][2] + g.t[2] * d;
      if (use_full && fz > kMinDepth) {
        full_sum += flow(g.r[0][0] * x + g.r[0][1] * y + g.r[0][2] + g.t[0] * d,
                         g.r[1][0] * x + g.r[1][1] * y + g.r[1][2] + g.t[1] * d, fz, u, v);
        full_count += 1;
      }
      const double tz = 1 + g.t[2] * d;
      if (use_translation && tz > kMinDepth) {
        translation_sum += flow(x + g.t[0] * d, y + g.t[1] * d, tz, u, v);
        translation_count += 1;
      }
    }
  }
  const double accum = beta * full_sum + (1 - beta) * translation_sum;
  const double valid = beta * full_count + (1 - beta) * translation_count;
  const double total = static_cast<double>(h * w);  // Σ of the weights β + (1 − β) over every pixel
  return valid / (total + 1e-8) < kMinValidShare ? kFarFrameDistance : accum / std::max(valid, 1e-12);
}

}  // namespace

at::Tensor frame_distance(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                          const at::Tensor& ii, const at::Tensor& jj, double beta, bool bidirectional) {
  FSLAM_CHECK(poses.dim() == 2 && poses.size(1) == 7, "frame_distance: poses must be [N, 7], got ", poses.sizes());
  FSLAM_CHECK(disps.dim() == 3 && disps.size(0) == poses.size(0), "frame_distance: disps must be [N, h, w], got ",
              disps.sizes());
  FSLAM_CHECK(intrinsics.dim() == 2 && intrinsics.size(0) == poses.size(0) && intrinsics.size(1) == 4,
              "frame_distance: intrinsics must be [N, 4], got ", intrinsics.sizes());
  FSLAM_CHECK(ii.sizes() == jj.sizes() && ii.dim() == 1, "frame_distance: ii and jj must be [E]");
  FSLAM_CHECK(ii.device().is_cpu() && jj.device().is_cpu(), "frame_distance: ii and jj must be host tensors");
  const int64_t e = ii.size(0), n = poses.size(0), h = disps.size(1), w = disps.size(2);
  const at::Tensor i_index = ii.to(at::kLong).contiguous(), j_index = jj.to(at::kLong).contiguous();
  const int64_t* is = i_index.data_ptr<int64_t>();
  const int64_t* js = j_index.data_ptr<int64_t>();
  for (int64_t k = 0; k < e; ++k) {
    FSLAM_CHECK(is[k] >= 0 && is[k] < n && js[k] >= 0 && js[k] < n, "frame_distance: pair ", k, " (", is[k], ", ",
                js[k], ") is outside the ", n, " frames");
  }
  at::Tensor result = at::empty({e}, at::kDouble);
  if (e == 0) return result;
  const HostMap map = read_map(poses, disps, intrinsics);
  double* out = result.data_ptr<double>();
  const int64_t grain = std::max<int64_t>(1, kPixelsPerTask / std::max<int64_t>(1, (bidirectional ? 2 : 1) * h * w));
  at::parallel_for(0, e, grain, [&](int64_t begin, int64_t end) {
    for (int64_t k = begin; k < end; ++k) {
      const double d = directed_distance(map, is[k], js[k], h, w, beta);
      out[k] = bidirectional ? 0.5 * (d + directed_distance(map, js[k], is[k], h, w, beta)) : d;
    }
  });
  return result;
}

}  // namespace fslam::slam
