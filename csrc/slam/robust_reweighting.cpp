#include "fslam/slam/robust_reweighting.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "fslam/geom/projective.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

constexpr double kCauchyEfficiency = 2.385, kRayleighMedian = 1.1774;

// T_ji = T_j·T_i⁻¹ of two [7] world→camera poses (t, q xyzw).
Eigen::Isometry3d relative_pose(const float* pose_i, const float* pose_j) {
  const auto rigid = [](const float* p) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = Eigen::Quaterniond(p[6], p[3], p[4], p[5]).toRotationMatrix();
    t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    return t;
  };
  return rigid(pose_j) * rigid(pose_i).inverse();
}

// One edge of cauchy_reweighted_at_map on the CPU: residual norms, their median over the confident pixels, factors.
void reweigh_edge(const float* weight, const float* target, const float* disp_i, const float* k_i, const float* k_j,
                  const Eigen::Isometry3d& pose_ji, int64_t h, int64_t w, double floor, float* out,
                  std::vector<double>& residuals, std::vector<double>& measured) {
  const Eigen::Matrix3d r = pose_ji.linear();
  const Eigen::Vector3d t = pose_ji.translation();
  measured.clear();
  for (int64_t p = 0; p < h * w; ++p) {
    const Eigen::Vector3d ray((p % w - k_i[2]) / k_i[0], (p / w - k_i[3]) / k_i[1], 1.0);
    const Eigen::Vector3d point = r * ray + t * static_cast<double>(disp_i[p]);
    double residual = std::numeric_limits<double>::quiet_NaN();
    if (point.z() > geom::kMinDepth) {
      const double u = k_j[0] * point.x() / point.z() + k_j[2], v = k_j[1] * point.y() / point.z() + k_j[3];
      residual = std::hypot(target[2 * p] - u, target[2 * p + 1] - v);
    }
    residuals[p] = residual;
    if (std::isfinite(residual) && weight[2 * p] > 0) measured.push_back(residual);
  }
  double scale = floor;
  if (!measured.empty()) {
    // torch's (nan)median of an even count is the lower of the two middle values.
    const auto middle = measured.begin() + static_cast<std::ptrdiff_t>((measured.size() - 1) / 2);
    std::nth_element(measured.begin(), middle, measured.end());
    scale = std::max(floor, *middle * (kCauchyEfficiency / kRayleighMedian));
  }
  for (int64_t p = 0; p < h * w; ++p) {
    const double q = residuals[p] / scale;
    const float factor = std::isfinite(q) ? static_cast<float>(1.0 / (1.0 + q * q)) : 1.0f;
    out[2 * p] = weight[2 * p] * factor;
    out[2 * p + 1] = weight[2 * p + 1] * factor;
  }
}

}  // namespace

at::Tensor cauchy_reweighted(const at::Tensor& weight, const at::Tensor& target, const at::Tensor& coords,
                             double floor) {
  FSLAM_CHECK(floor > 0, "robust reweighting: the scale floor must be > 0 grid px, got ", floor);
  FSLAM_CHECK(
      weight.dim() == 5 && weight.size(-1) == 2 && target.sizes() == weight.sizes() && coords.sizes() == weight.sizes(),
      "robust reweighting: weight, target and coords must be one [B, E, h, w, 2] shape, got ", weight.sizes(), ", ",
      target.sizes(), ", ", coords.sizes());
  const at::Tensor residual = (target - coords).norm(2, -1);  // [B, E, h, w]
  const at::Tensor measured = at::isfinite(residual) & (weight.select(-1, 0) > 0);
  const at::Tensor nan = at::full({}, std::numeric_limits<float>::quiet_NaN(), residual.options());
  const at::Tensor median = std::get<0>(at::where(measured, residual, nan).flatten(2).nanmedian(-1));  // [B, E]
  const at::Tensor scale =
      at::where(at::isfinite(median), median * (kCauchyEfficiency / kRayleighMedian), at::zeros_like(median))
          .clamp_min(floor)
          .view({median.size(0), median.size(1), 1, 1});
  const at::Tensor factor =
      at::where(at::isfinite(residual), (residual / scale).square().add(1).reciprocal(), at::ones_like(residual));
  return weight * factor.unsqueeze(-1).to(weight.scalar_type());
}

at::Tensor cauchy_reweighted_at_map(const at::Tensor& weight, const at::Tensor& target, const at::Tensor& poses,
                                    const at::Tensor& disps, const at::Tensor& intrinsics, const at::Tensor& ii,
                                    const at::Tensor& jj, double floor) {
  bool direct = true;
  for (const at::Tensor* t : {&weight, &target, &poses, &disps, &intrinsics}) {
    direct = direct && t->is_cpu() && t->scalar_type() == at::kFloat;
  }
  if (!direct) {
    const geom::EdgeProjection at_map = geom::project_edges(poses, disps, intrinsics, ii, jj, false);
    const at::Tensor coords = at::where(at_map.in_front.unsqueeze(-1), at_map.coords,
                                        at::full({}, std::numeric_limits<float>::quiet_NaN(), at_map.coords.options()));
    return cauchy_reweighted(weight, target, coords.to(weight.scalar_type()), floor);
  }
  FSLAM_CHECK(floor > 0, "robust reweighting: the scale floor must be > 0 grid px, got ", floor);
  FSLAM_CHECK(poses.dim() == 3 && poses.size(2) == 7 && disps.dim() == 4 && intrinsics.dim() == 3 &&
                  intrinsics.size(2) == 4 && disps.size(1) == poses.size(1) && intrinsics.size(1) == poses.size(1),
              "robust reweighting: poses [B, N, 7], disps [B, N, h, w] and intrinsics [B, N, 4] expected, got ",
              poses.sizes(), ", ", disps.sizes(), ", ", intrinsics.sizes());
  const int64_t b = poses.size(0), n = poses.size(1), e = ii.numel(), h = disps.size(2), w = disps.size(3);
  FSLAM_CHECK(ii.dim() == 1 && jj.dim() == 1 && jj.numel() == e && weight.dim() == 5 &&
                  weight.sizes() == at::IntArrayRef({b, e, h, w, 2}) && target.sizes() == weight.sizes(),
              "robust reweighting: weight and target must be [B, E, h, w, 2] for ", e, " edges of a ", h, "x", w,
              " grid, got ", weight.sizes(), " and ", target.sizes());
  const at::Tensor ii64 = ii.to(at::kLong).contiguous(), jj64 = jj.to(at::kLong).contiguous();
  const int64_t* from = ii64.data_ptr<int64_t>();
  const int64_t* to = jj64.data_ptr<int64_t>();
  for (int64_t k = 0; k < e; ++k) {
    FSLAM_CHECK(from[k] >= 0 && from[k] < n && to[k] >= 0 && to[k] < n, "robust reweighting: edge ", k, " (", from[k],
                ", ", to[k], ") outside the ", n, " frames");
  }
  const at::Tensor pose = poses.contiguous(), disp = disps.contiguous(), k_all = intrinsics.contiguous();
  const at::Tensor wt = weight.contiguous(), tg = target.contiguous();
  at::Tensor out = at::empty_like(wt);
  const int64_t hw = h * w;
  at::parallel_for(0, b * e, 1, [&](int64_t begin, int64_t end) {
    std::vector<double> residuals(static_cast<size_t>(hw)), measured;
    measured.reserve(static_cast<size_t>(hw));
    for (int64_t be = begin; be < end; ++be) {
      const int64_t batch = be / e, i = batch * n + from[be % e], j = batch * n + to[be % e];
      reweigh_edge(wt.data_ptr<float>() + be * hw * 2, tg.data_ptr<float>() + be * hw * 2,
                   disp.data_ptr<float>() + i * hw, k_all.data_ptr<float>() + i * 4, k_all.data_ptr<float>() + j * 4,
                   relative_pose(pose.data_ptr<float>() + i * 7, pose.data_ptr<float>() + j * 7), h, w, floor,
                   out.data_ptr<float>() + be * hw * 2, residuals, measured);
    }
  });
  return out;
}

}  // namespace fslam::slam
