#include "fslam/slam/graph_update.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <vector>

#include "fslam/slam/host_sync.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

// Inactive edges join a BA when both their ends are at least the first free pose minus this (DROID-SLAM
// factor_graph.py update: ii_inac >= t0 - 3 and jj_inac >= t0 - 3).
constexpr int64_t kInactiveReach = 3;

}  // namespace

void update_graph(FlowSource& source, KeyframeBuffer& buffer, FactorGraph& graph, const GraphUpdateOptions& options) {
  if (graph.empty() || options.iterations <= 0) return;
  const int64_t first_free =
      options.first_free_pose >= 0 ? options.first_free_pose : std::max<int64_t>(1, graph.min_i() + 1);
  std::vector<const InactiveEdge*> inactive;
  int64_t s0 = graph.min_slot();
  if (options.use_inactive) {
    for (const InactiveEdge& e : graph.inactive()) {
      if (e.i >= first_free - kInactiveReach && e.j >= first_free - kInactiveReach) {
        inactive.push_back(&e);
        s0 = std::min({s0, e.i, e.j});
      }
    }
  }
  const int64_t n = buffer.size() - s0;

  GraphUpdate update;
  update.poses = buffer.poses().narrow(0, s0, n).unsqueeze(0).clone();
  update.disps = buffer.disps().narrow(0, s0, n).unsqueeze(0).clone();
  update.intrinsics = buffer.intrinsics().narrow(0, s0, n).unsqueeze(0).clone();
  update.ii = graph.ii() - s0;
  update.jj = graph.jj() - s0;
  for (int64_t k = 0; k < n; ++k) update.encodings.push_back(&buffer.encoding(s0 + k));
  for (GraphEdge& edge : graph.edges()) update.edge_states.push_back(&edge.state);
  if (!inactive.empty()) {
    std::vector<int64_t> ii, jj;
    std::vector<at::Tensor> target, weight;
    for (const InactiveEdge* e : inactive) {
      ii.push_back(e->i - s0);
      jj.push_back(e->j - s0);
      target.push_back(e->target);
      weight.push_back(e->weight);
    }
    update.inactive_ii = at::tensor(ii, at::kLong);
    update.inactive_jj = at::tensor(jj, at::kLong);
    update.inactive_target = at::stack(target).unsqueeze(0);
    update.inactive_weight = at::stack(weight).unsqueeze(0);
  }
  update.memory_efficient = options.memory_efficient;
  update.ba = options.ba;
  update.ba.fixed_poses = std::clamp<int64_t>(first_free - s0, 0, n);
  for (int64_t iteration = 0; iteration < options.iterations; ++iteration) {
    const bool use_geometry = options.ba.use_geometry && !(options.geometry_after_first && iteration == 0);
    // A source's convergence holds for the cost it minimised: the first geometry iteration after a flow-only one
    // solves another problem, so it runs whatever the flow-only update reported.
    if (use_geometry != update.ba.use_geometry) update.converged = false;
    update.ba.use_geometry = use_geometry;
    // Edges age by the call's iterations whether or not they ran, so the graph's bookkeeping (max_age) is the
    // same with and without the early stop.
    if (!update.converged) source.update(update);
    graph.age_all();
  }
  // One read per call, after all its iterations (none inside an update).
  FSLAM_CHECK(read_bool(at::isfinite(update.poses).all().logical_and(at::isfinite(update.disps).all())),
              "SLAM update produced non-finite poses or depths (window of ", n, " keyframes from slot ", s0, ")");
  buffer.poses().narrow(0, s0, n).copy_(update.poses[0]);
  buffer.disps().narrow(0, s0, n).copy_(update.disps[0]);
}

}  // namespace fslam::slam
