#include "fslam/slam/frame_distance.h"

#include <ATen/ATen.h>

#include <utility>

#include "fslam/geom/projective.h"
#include "fslam/geom/se3.h"
#include "fslam/slam/host_sync.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

// Pairs per batch: bounds the working memory to about 64 · h · w · 64 bytes of points.
constexpr int64_t kChunk = 64;
// frame_distance_kernel's MIN_DEPTH (src/droid_kernels.cu: 0.25; the Python projective ops use 0.2).
constexpr double kMinDepth = 0.25;
// A pair whose in-front weight falls below this share of the total is "far" (frame_distance_kernel).
constexpr double kMinValidShare = 0.75;

// ‖flow‖ of the points Xj [E, h, w, 3] seen from pixel (u, v), with the in-front test Z > kMinDepth.
std::pair<at::Tensor, at::Tensor> flow_magnitude(const at::Tensor& xj, const at::Tensor& u, const at::Tensor& v,
                                                 const at::Tensor& intrinsics) {
  const at::Tensor fx = intrinsics.select(-1, 0).view({-1, 1, 1}), fy = intrinsics.select(-1, 1).view({-1, 1, 1});
  const at::Tensor cx = intrinsics.select(-1, 2).view({-1, 1, 1}), cy = intrinsics.select(-1, 3).view({-1, 1, 1});
  const at::Tensor z = xj.select(-1, 2);
  const at::Tensor in_front = z > kMinDepth;
  const at::Tensor safe_z = at::where(in_front, z, at::ones_like(z));
  const at::Tensor du = fx * xj.select(-1, 0) / safe_z + cx - u;
  const at::Tensor dv = fy * xj.select(-1, 1) / safe_z + cy - v;
  return {at::sqrt(du * du + dv * dv), in_front};
}

at::Tensor directed_distance(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                             const at::Tensor& ii, const at::Tensor& jj, double beta) {
  const at::Tensor relative = geom::se3::mul(poses.index_select(0, jj), geom::se3::inv(poses.index_select(0, ii)));
  const at::Tensor d = disps.index_select(0, ii).to(at::kDouble);       // [E, h, w]
  const at::Tensor k = intrinsics.index_select(0, ii).to(at::kDouble);  // [E, 4]
  const int64_t h = d.size(1), w = d.size(2);
  const auto options = d.options();
  const at::Tensor v = at::arange(h, options).view({1, h, 1}).expand_as(d);
  const at::Tensor u = at::arange(w, options).view({1, 1, w}).expand_as(d);
  const at::Tensor x = (u - k.select(-1, 2).view({-1, 1, 1})) / k.select(-1, 0).view({-1, 1, 1});
  const at::Tensor y = (v - k.select(-1, 3).view({-1, 1, 1})) / k.select(-1, 1).view({-1, 1, 1});
  const at::Tensor homogeneous = at::stack({x, y, at::ones_like(x), d}, -1);  // [E, h, w, 4]
  // Not expanded over the pixels: so3::rotate then rotates them by the edge's matrix.
  const at::Tensor pose = relative.to(at::kDouble).view({-1, 1, 1, 7});
  const at::Tensor full = geom::se3::act(pose, homogeneous).narrow(-1, 0, 3);
  const at::Tensor translated = homogeneous.narrow(-1, 0, 3) + d.unsqueeze(-1) * pose.narrow(-1, 0, 3);
  const auto [full_flow, full_valid] = flow_magnitude(full, u, v, k);
  const auto [translation_flow, translation_valid] = flow_magnitude(translated, u, v, k);
  const at::Tensor wf = beta * full_valid.to(at::kDouble), wt = (1.0 - beta) * translation_valid.to(at::kDouble);
  const at::Tensor accum = (wf * full_flow + wt * translation_flow).flatten(1).sum(1);
  const at::Tensor valid = (wf + wt).flatten(1).sum(1);
  const double total = static_cast<double>(h * w);  // Σ of the weights β + (1 − β) over every pixel
  return at::where(valid / (total + 1e-8) < kMinValidShare, at::full_like(valid, kFarFrameDistance),
                   accum / valid.clamp_min(1e-12));
}

}  // namespace

at::Tensor frame_distance(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                          const at::Tensor& ii, const at::Tensor& jj, double beta, bool bidirectional) {
  FSLAM_CHECK(poses.dim() == 2 && poses.size(1) == 7, "frame_distance: poses must be [N, 7], got ", poses.sizes());
  FSLAM_CHECK(disps.dim() == 3 && disps.size(0) == poses.size(0), "frame_distance: disps must be [N, h, w], got ",
              disps.sizes());
  FSLAM_CHECK(ii.sizes() == jj.sizes() && ii.dim() == 1, "frame_distance: ii and jj must be [E]");
  const int64_t e = ii.size(0);
  const at::Tensor ii_on_device = upload(ii, poses.device()), jj_on_device = upload(jj, poses.device());
  at::Tensor result = at::empty({e}, poses.options().dtype(at::kDouble));
  for (int64_t start = 0; start < e; start += kChunk) {
    const int64_t n = std::min(kChunk, e - start);
    const at::Tensor i = ii_on_device.narrow(0, start, n), j = jj_on_device.narrow(0, start, n);
    at::Tensor d = directed_distance(poses, disps, intrinsics, i, j, beta);
    if (bidirectional) d = 0.5 * (d + directed_distance(poses, disps, intrinsics, j, i, beta));
    result.narrow(0, start, n).copy_(d);
  }
  return read_to_host(result, at::kDouble);
}

}  // namespace fslam::slam
