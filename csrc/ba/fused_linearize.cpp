// The fused linearisation (residuals.h, linearize_fused): the same residuals, weights and Jacobians as the ATen
// composite `linearize`, computed per (edge, pixel) by fused_pixel.h with float64 arithmetic, on the CPU
// (at::parallel_for over edges) or by our CUDA kernels (ba_dispatch.h). Two passes: the flow rows of every edge
// (which also mark the pixels with a valid flow row of weight > 0), then the geometry rows, which need that support
// map of frame j.
#include <ATen/ATen.h>
#include <ATen/Dispatch.h>

#include <cstring>
#include <vector>

#include "ba_dispatch.h"
#include "fslam/ba/bundle_adjustment.h"
#include "fslam/device/host_read.h"
#include "fslam/device/upload.h"
#include "fslam/geom/projective.h"
#include "fslam/geom/se3.h"
#include "fslam/util/check.h"
#include "fused_pixel.h"
#include "fused_problem.h"
#include "residuals.h"

namespace fslam::ba {
namespace {

using fused::EdgeGeometry;

void quat_matrix(double x, double y, double z, double w, double* r) {
  const double m[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
                       2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                       2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
  std::memcpy(r, m, sizeof(m));
}

// Adj(T) = [[R, hat(t)·R], [0, R]].
void adjoint(const double* r, const double* t, double* a) {
  const double hat[9] = {0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0};
  for (int k = 0; k < 36; ++k) a[k] = 0.0;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) {
      double tr = 0.0;
      for (int k = 0; k < 3; ++k) tr += hat[row * 3 + k] * r[k * 3 + col];
      a[row * 6 + col] = r[row * 3 + col];
      a[row * 6 + col + 3] = tr;
      a[(row + 3) * 6 + col + 3] = r[row * 3 + col];
    }
  }
}

// The relative poses of every (batch, edge), on the host (the poses are small).
std::vector<EdgeGeometry> edge_geometry(const at::Tensor& poses, const at::Tensor& intrinsics,
                                        const std::vector<int64_t>& ii, const std::vector<int64_t>& jj) {
  const int64_t batch = poses.size(0), edges = static_cast<int64_t>(ii.size());
  const at::Tensor host_poses = device::read_to_host(poses, poses.scalar_type());
  const at::Tensor pose_ji = geom::se3::mul(host_poses.index_select(1, at::tensor(jj)),
                                            geom::se3::inv(host_poses.index_select(1, at::tensor(ii))))
                                 .to(at::kDouble)
                                 .contiguous();
  const at::Tensor pose_ij = geom::se3::inv(pose_ji).contiguous();
  const at::Tensor k = device::read_to_host(intrinsics, at::kDouble);
  const int64_t n = intrinsics.size(1);
  std::vector<EdgeGeometry> out(static_cast<size_t>(batch * edges));
  const double* pji = pose_ji.data_ptr<double>();
  const double* pij = pose_ij.data_ptr<double>();
  const double* kk = k.data_ptr<double>();
  for (int64_t b = 0; b < batch; ++b) {
    for (int64_t e = 0; e < edges; ++e) {
      EdgeGeometry& g = out[b * edges + e];
      const double* a = pji + (b * edges + e) * 7;
      const double* c = pij + (b * edges + e) * 7;
      quat_matrix(a[3], a[4], a[5], a[6], g.r_ji);
      quat_matrix(c[3], c[4], c[5], c[6], g.r_ij);
      for (int q = 0; q < 3; ++q) {
        g.t_ji[q] = a[q];
        g.t_ij[q] = c[q];
      }
      adjoint(g.r_ji, g.t_ji, g.adj_ji);
      adjoint(g.r_ij, g.t_ij, g.adj_ij);
      g.i = ii[e];
      g.j = jj[e];
      g.batch = b;
      for (int q = 0; q < 4; ++q) {
        g.k_i[q] = kk[(b * n + g.i) * 4 + q];
        g.k_j[q] = kk[(b * n + g.j) * 4 + q];
      }
    }
  }
  return out;
}

}  // namespace

FusedProblem prepare_fused_problem(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                   const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target,
                                   const at::Tensor& weight, const BaOptions& options) {
  options.check();
  FSLAM_CHECK(fused_supports(disps.device()), "the fused BA linearisation runs on CPU tensors",
              fused_cuda_compiled() ? " or CUDA tensors" : "", " (got ", disps.device(), ")");
  FSLAM_CHECK(poses.dim() == 3 && disps.dim() == 4 && target.dim() == 5 && weight.sizes() == target.sizes() &&
                  target.size(1) == ii.size(0) && target.size(2) == disps.size(2) && target.size(3) == disps.size(3),
              "linearize_fused: target/weight must be [B, E, h, w, 2], got ", target.sizes(), " and ", weight.sizes());
  FSLAM_CHECK(poses.scalar_type() == disps.scalar_type() && target.scalar_type() == disps.scalar_type() &&
                  weight.scalar_type() == disps.scalar_type(),
              "linearize_fused: poses, disps, target and weight must share one dtype");
  FSLAM_CHECK(poses.device() == disps.device() && target.device() == disps.device() &&
                  weight.device() == disps.device() && intrinsics.device() == disps.device(),
              "linearize_fused: poses, disps, intrinsics, target and weight must share one device");
  FusedProblem problem;
  problem.batch = disps.size(0);
  const int64_t n = disps.size(1), h = disps.size(2), w = disps.size(3), e = ii.size(0);
  // Both edge lists in one read (a synchronisation on a GPU).
  const at::Tensor edges_cpu = device::read_to_host(at::stack({ii.to(at::kLong), jj.to(at::kLong)}), at::kLong);
  const int64_t* edges = edges_cpu.data_ptr<int64_t>();
  problem.ii.assign(edges, edges + e);
  problem.jj.assign(edges + e, edges + 2 * e);
  for (int64_t k = 0; k < e; ++k) {
    FSLAM_CHECK(problem.ii[k] >= 0 && problem.ii[k] < n && problem.jj[k] >= 0 && problem.jj[k] < n &&
                    problem.ii[k] != problem.jj[k],
                "edge ", k, " (", problem.ii[k], ", ", problem.jj[k], ") is invalid");
  }
  problem.geometry = edge_geometry(poses, intrinsics, problem.ii, problem.jj);
  const int64_t rows = options.use_geometry ? 4 : 2;
  problem.constants = fused::PixelConstants{
      e, n, h, w, rows, options.weight_scale, options.geometry_tau * options.geometry_tau, geom::kMinDepth};
  problem.disps = disps.contiguous();
  problem.target = target.contiguous();
  problem.weight = weight.contiguous();
  return problem;
}

Linearization linearize_fused(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                              const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target,
                              const at::Tensor& weight, const BaOptions& options) {
  const FusedProblem problem = prepare_fused_problem(poses, disps, intrinsics, ii, jj, target, weight, options);
  const fused::PixelConstants& c = problem.constants;
  const int64_t b = problem.batch, n = c.frames, h = c.h, w = c.w, e = c.edges, hw = h * w, rows = c.rows;
  const at::TensorOptions opts = disps.options();
  Linearization out;
  out.residual = at::empty({b, e, hw, rows}, opts);
  out.weight = at::empty({b, e, hw, rows}, opts);
  out.jac_pose_i = at::empty({b, e, hw, rows, 6}, opts);
  out.jac_pose_j = at::empty({b, e, hw, rows, 6}, opts);
  out.jac_disp = at::empty({b, e, hw, rows}, opts);
  out.flow_valid = at::empty({b, e, h, w}, opts.dtype(at::kBool));
  at::Tensor row_support = at::empty({b, e, hw}, opts.dtype(at::kByte));
  if (options.use_geometry) {
    out.geometry_active = at::empty({b, e, h, w}, opts.dtype(at::kBool));
    out.jac_sample = at::empty({b, e, hw, 2}, opts);
    out.corner_index = at::empty({b, e, hw, 4}, opts.dtype(at::kLong));
    out.corner_weight = at::empty({b, e, hw, 4}, opts);
  }
  const at::Tensor &d = problem.disps, &t = problem.target, &wt = problem.weight;
  const std::vector<EdgeGeometry>& geo = problem.geometry;
  const std::vector<int64_t>& ii_v = problem.ii;
  // The edges' geometry on the device of the kernels (on the CPU a view of `geo`: no copy).
  const at::Tensor geo_device = device::upload(
      at::from_blob(const_cast<EdgeGeometry*>(geo.data()), {static_cast<int64_t>(geo.size() * sizeof(EdgeGeometry))},
                    at::TensorOptions().dtype(at::kByte)),
      disps.device());
  AT_DISPATCH_FLOATING_TYPES(d.scalar_type(), "ba_linearize_fused", [&] {
    fused::LinearizationData<scalar_t> data{};
    data.disps = d.data_ptr<scalar_t>();
    data.target = t.data_ptr<scalar_t>();
    data.weight = wt.data_ptr<scalar_t>();
    data.residual = out.residual.data_ptr<scalar_t>();
    data.row_weight = out.weight.data_ptr<scalar_t>();
    data.jac_pose_i = out.jac_pose_i.data_ptr<scalar_t>();
    data.jac_pose_j = out.jac_pose_j.data_ptr<scalar_t>();
    data.jac_disp = out.jac_disp.data_ptr<scalar_t>();
    data.flow_valid = out.flow_valid.data_ptr<bool>();
    data.row_support = row_support.data_ptr<unsigned char>();
    linearize_flow(geo_device, c, data, b * e * hw);
    if (!options.use_geometry) return;
    // Support of every frame's depth: OR over the edges leaving it, as a sum of 0/1 values (exact in float32, so
    // independent of the summation order).
    const at::Tensor frame_support =
        at::zeros({b, n, hw}, opts.dtype(at::kFloat))
            .index_add(1, device::upload(at::tensor(ii_v), disps.device()), row_support.to(at::kFloat))
            .gt(0)
            .to(at::kByte)
            .contiguous();
    data.frame_support = frame_support.data_ptr<unsigned char>();
    data.geometry_active = out.geometry_active.data_ptr<bool>();
    data.jac_sample = out.jac_sample.data_ptr<scalar_t>();
    data.corner_index = out.corner_index.data_ptr<int64_t>();
    data.corner_weight = out.corner_weight.data_ptr<scalar_t>();
    linearize_geometry(geo_device, c, data, b * e * hw);
  });
  return out;
}

}  // namespace fslam::ba
