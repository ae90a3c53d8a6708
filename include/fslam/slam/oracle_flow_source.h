// The oracle flow source: correspondences induced by a sequence's ground truth, for testing the SLAM machinery
// on its own (DESIGN.md §4 slam/; issue 9).
//
// For an edge (i, j) the target is π(T_j·T_i⁻¹·π⁻¹(u_i, 1/Z_i(u_i))) with the ground-truth poses T and depth Z
// sampled on the grid (grid pixel u is working-resolution pixel 8·u, consistent with intrinsics / 8); the
// confidence is 1 where the ground-truth depth is valid and the point is in front of camera j (Z > kMinDepth),
// also where it lands outside the image — the BA's flow-row rule, and the target is exact there too —, 0 elsewhere
// (and on every edge that touches a frame without a ground-truth pose). The estimate's poses and depths come only
// from the BA run on these targets: no ground-truth pose or depth is copied into the state. The motion filter's
// mean flow is over the weighted pixels that land inside the frame (the flow a network could see).
#pragma once

#include "fslam/slam/flow_source.h"

namespace fslam::slam {

struct OracleFlowOptions {
  // Depth (metres) assumed where a frame has a pose but no ground-truth depth (0: such pixels get weight 0). A
  // constant depth gives the exact flow only for rotations and a static camera: for datasets without depth.
  double fallback_depth = 0.0;
};

class OracleFlowSource final : public FlowSource {
 public:
  explicit OracleFlowSource(OracleFlowOptions options = {});
  // Needs frame.cam_from_world for a weighted flow; frame.depth (or fallback_depth) for the inverse depth.
  FrameEncoding encode(const data::Frame& frame, const at::Tensor& grid_intrinsics) override;
  void encode_keyframe(const data::Frame&, FrameEncoding&) override {}  // every frame's truth is in encode()
  double motion(const FrameEncoding& keyframe, const FrameEncoding& frame, const at::Tensor& grid_intrinsics) override;
  void update(GraphUpdate& update) override;
  std::string name() const override { return "oracle"; }

 private:
  OracleFlowOptions options_;
};

}  // namespace fslam::slam
