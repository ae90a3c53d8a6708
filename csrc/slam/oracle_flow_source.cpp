#include "fslam/slam/oracle_flow_source.h"

#include <ATen/ATen.h>

#include "fslam/ba/bundle_adjustment.h"
#include "fslam/geom/projective.h"
#include "fslam/slam/host_sync.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

// Encoding layout: {ground-truth world→camera pose [7] (zeros without one), inverse depth [h, w] (0 = invalid),
// has_pose [] bool}.
constexpr size_t kPose = 0, kDisp = 1, kHasPose = 2;

struct Correspondences {
  at::Tensor target;  // [1, E, h, w, 2]
  at::Tensor weight;  // [1, E, h, w, 2]
  at::Tensor inside;  // [1, E, h, w] bool: weighted and landing inside frame j
};

// Ground-truth induced targets on the edges ii → jj of the frames `encodings`.
Correspondences induce(const std::vector<const FrameEncoding*>& encodings, const at::Tensor& intrinsics,
                       const at::Tensor& ii, const at::Tensor& jj) {
  std::vector<at::Tensor> poses, disps, has_pose;
  for (const FrameEncoding* e : encodings) {
    FSLAM_CHECK(e != nullptr && e->size() == 3, "oracle flow source: a frame has no oracle encoding");
    poses.push_back((*e)[kPose]);
    disps.push_back((*e)[kDisp]);
    has_pose.push_back((*e)[kHasPose]);
  }
  const at::Tensor gt_poses = at::stack(poses).unsqueeze(0);
  const at::Tensor gt_disps = at::stack(disps).unsqueeze(0);
  const at::Tensor posed = at::stack(has_pose);
  const geom::EdgeProjection projection = geom::project_edges(gt_poses, gt_disps, intrinsics, ii, jj, false);
  const int64_t h = gt_disps.size(2), w = gt_disps.size(3);
  const at::Tensor coords0 = geom::pixel_grid(h, w, projection.coords.options());
  const at::Tensor depth_valid = gt_disps.index_select(1, ii) > 0;
  const at::Tensor edge_posed = (posed.index_select(0, ii) & posed.index_select(0, jj)).view({1, -1, 1, 1});
  // The BA's flow-row rule (DROID-SLAM's): a point in front of camera j counts, also where it lands outside the
  // image; its target there is as exact as inside. A keyframe pixel seen by no other keyframe is constrained too.
  const at::Tensor valid = projection.in_front & depth_valid & edge_posed;
  Correspondences out;
  out.target = at::where(valid.unsqueeze(-1), projection.coords, coords0.expand_as(projection.coords));
  out.weight = valid.unsqueeze(-1).to(at::kFloat).expand({-1, -1, -1, -1, 2}).contiguous();
  out.inside = valid & projection.inside;
  return out;
}

}  // namespace

OracleFlowSource::OracleFlowSource(OracleFlowOptions options) : options_(options) {
  FSLAM_CHECK(options_.fallback_depth >= 0, "oracle fallback_depth must be >= 0, got ", options_.fallback_depth);
}

FrameEncoding OracleFlowSource::encode(const data::Frame& frame, const at::Tensor& grid_intrinsics) {
  const int64_t h = frame.height() / 8, w = frame.width() / 8;
  const bool has_pose = frame.cam_from_world.has_value();
  const at::Tensor pose = has_pose ? frame.cam_from_world->to(at::kFloat) : at::zeros({7}, at::kFloat);
  at::Tensor disp;
  if (frame.depth.has_value()) {
    // Grid pixel u is working-resolution pixel 8·u (intrinsics / 8): sample the depth there.
    const at::Tensor depth = frame.depth->to(at::kFloat).slice(0, 0, 8 * h, 8).slice(1, 0, 8 * w, 8);
    disp = at::where(depth > 0, 1.0 / depth.clamp_min(1e-6), at::zeros_like(depth));
  } else if (options_.fallback_depth > 0) {
    disp = at::full({h, w}, 1.0 / options_.fallback_depth, at::kFloat);
  } else {
    disp = at::zeros({h, w}, at::kFloat);
  }
  return {pose, disp.contiguous(), at::scalar_tensor(has_pose, at::kBool)};
}

double OracleFlowSource::motion(const FrameEncoding& keyframe, const FrameEncoding& frame,
                                const at::Tensor& grid_intrinsics) {
  const at::Tensor intrinsics = grid_intrinsics.to(at::kFloat).view({1, 1, 4}).expand({1, 2, 4});
  const at::Tensor ii = at::zeros({1}, at::kLong), jj = at::ones({1}, at::kLong);
  const Correspondences c = induce({&keyframe, &frame}, intrinsics, ii, jj);
  // The flow a network could see: of the pixels that stay inside the frame.
  const at::Tensor valid = c.inside.to(at::kFloat);
  const at::Tensor coords0 = geom::pixel_grid(valid.size(2), valid.size(3), c.target.options());
  // One read for both sums.
  const at::Tensor sums =
      read_to_host(at::stack({valid.sum(), ((c.target - coords0).norm(2, -1) * valid).sum()}), at::kDouble);
  const double count = sums[0].item<double>(), flow = sums[1].item<double>();  // host tensors
  if (count == 0) return 0.0;                                                  // no ground truth: no measurable motion
  return flow / count;
}

void OracleFlowSource::update(GraphUpdate& update) {
  const Correspondences c = induce(update.encodings, update.intrinsics, update.ii, update.jj);
  ba::BaProblem problem;
  problem.poses = update.poses;
  problem.disps = update.disps;
  problem.intrinsics = update.intrinsics;
  problem.ii = update.ii;
  problem.jj = update.jj;
  problem.target = c.target;
  problem.weight = c.weight;
  if (update.inactive_ii.defined() && update.inactive_ii.numel() > 0) {
    problem.ii = at::cat({update.inactive_ii, update.ii});
    problem.jj = at::cat({update.inactive_jj, update.jj});
    problem.target = at::cat({update.inactive_target.to(c.target.options()), c.target}, 1);
    problem.weight = at::cat({update.inactive_weight.to(c.weight.options()), c.weight}, 1);
  }
  for (size_t k = 0; k < update.edge_states.size(); ++k) {
    EdgeFlowState* s = update.edge_states[k];
    if (s == nullptr) continue;
    s->target = c.target[0][static_cast<int64_t>(k)].clone();
    s->weight = c.weight[0][static_cast<int64_t>(k)].clone();
  }
  const ba::BaResult solved = ba::bundle_adjust(problem, update.ba);
  update.poses = solved.poses;
  update.disps = solved.disps;
}

}  // namespace fslam::slam
