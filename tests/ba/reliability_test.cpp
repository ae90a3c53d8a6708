#include "fslam/ba/reliability.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ba_scene.h"
#include "fslam/geom/projective.h"
#include "fslam/util/check.h"
#include "residuals.h"

namespace fslam::ba {
namespace {

// A constructed case: the truth, with edge 0's flow corrupted by 8 px in a box (M_edge = 0 there) and frame 2's
// inverse depth multiplied by 8 in another box (the geometry residual of the edges leaving frame 2 explodes there:
// M_node = 0).
TEST(Reliability, MasksOnAConstructedCase) {
  testing::SceneOptions o;
  o.frames = 5;
  o.band = 1;
  const testing::Scene s = testing::make_scene(o);
  at::Tensor target = s.target.clone();
  target[0][0].narrow(0, 8, 6).narrow(1, 10, 8).add_(8.0);
  at::Tensor disps = s.disps.clone();
  disps[0][2].narrow(0, 4, 6).narrow(1, 12, 6).mul_(8.0);
  const ReliabilityMasks m = reliability_masks(s.poses, disps, s.intrinsics, s.ii, s.jj, target);

  // Edge mask: 0 in the corrupted box of edge 0, 1 at clean pixels of edges not touching the depth box wherever
  // the point is in front of camera j (the flow rows' validity, also outside the image).
  EXPECT_EQ(m.edge[0][0].narrow(0, 8, 6).narrow(1, 10, 8).max().item<double>(), 0.0);
  const at::Tensor valid0 = geom::project_edges(s.poses, s.disps, s.intrinsics, s.ii, s.jj, false).in_front[0][0];
  const at::Tensor clean0 = m.edge[0][0].narrow(0, 16, 8);
  EXPECT_TRUE(at::equal(clean0, valid0.narrow(0, 16, 8).to(clean0.scalar_type())));
  // Node mask of frame 2: 0 in the depth box, 1 on clean pixels that have a valid edge.
  EXPECT_EQ(m.node[0][2].narrow(0, 4, 6).narrow(1, 12, 6).max().item<double>(), 0.0);
  EXPECT_EQ(m.node[0][2].narrow(0, 14, 10).narrow(1, 10, 12).min().item<double>(), 1.0);
  EXPECT_GT(m.mean_geometry_residual[0][2].narrow(0, 4, 6).narrow(1, 12, 6).min().item<double>(), 5.0);
  // Frame 0's clean interior is consistent.
  EXPECT_EQ(m.node[0][0].narrow(0, 4, 16).narrow(1, 8, 16).min().item<double>(), 1.0);

  // Against a per-pixel recomputation from the definitions.
  const ResidualTerms flow = flow_residual(s.poses, disps, s.intrinsics, s.ii, s.jj, target);
  const ResidualTerms geo = geometry_residual(s.poses, disps, s.intrinsics, s.ii, s.jj);
  const int64_t h = o.h, w = o.w, e_count = s.ii.size(0);
  const at::Tensor geo_r = geo.residual.contiguous(), flow_r = flow.residual.contiguous();
  const at::Tensor geo_v = geo.valid.contiguous(), flow_v = flow.valid.contiguous();
  const at::Tensor node_m = m.node.to(at::kDouble).contiguous(), edge_m = m.edge.to(at::kDouble).contiguous();
  const at::Tensor mask_m = m.mask.to(at::kDouble).contiguous();
  const auto gr = geo_r.accessor<double, 5>(), fr = flow_r.accessor<double, 5>();
  const auto gv = geo_v.accessor<bool, 4>(), fv = flow_v.accessor<bool, 4>();
  const auto nm = node_m.accessor<double, 4>(), em = edge_m.accessor<double, 4>(), mm = mask_m.accessor<double, 4>();
  std::vector<int64_t> src(e_count);
  for (int64_t e = 0; e < e_count; ++e) src[e] = s.ii[e].item<int64_t>();
  for (int64_t frame = 0; frame < o.frames; ++frame) {
    for (int64_t y = 0; y < h; ++y) {
      for (int64_t x = 0; x < w; ++x) {
        double sum = 0.0;
        int count = 0;
        for (int64_t e = 0; e < e_count; ++e) {
          if (src[e] != frame || !gv[0][e][y][x]) continue;
          sum += std::hypot(gr[0][e][y][x][0], gr[0][e][y][x][1]);
          ++count;
        }
        const double node = (count > 0 && sum / count < 5.0) ? 1.0 : 0.0;
        ASSERT_EQ(nm[0][frame][y][x], node) << frame << " " << x << " " << y;
        for (int64_t e = 0; e < e_count; ++e) {
          if (src[e] != frame) continue;
          const double l1 = std::abs(fr[0][e][y][x][0]) + std::abs(fr[0][e][y][x][1]);  // the paper's L_flow
          const double edge = (fv[0][e][y][x] && l1 < 5.0) ? 1.0 : 0.0;
          ASSERT_EQ(em[0][e][y][x], edge);
          ASSERT_EQ(mm[0][e][y][x], edge * node);
        }
      }
    }
  }
  EXPECT_FALSE(m.mask.requires_grad());
}

// M_edge thresholds the L1 norm of the flow residual: a residual of (3, 3) px (L1 6, L2 4.24) is unreliable at
// τ_edge = 5, one of (2, 2) (L1 4) is reliable.
TEST(Reliability, EdgeMaskThresholdsTheL1NormOfTheFlowResidual) {
  testing::SceneOptions o;
  o.frames = 3;
  o.band = 1;
  const testing::Scene s = testing::make_scene(o);
  at::Tensor target = s.target.clone();
  target[0][0].narrow(0, 4, 4).narrow(1, 4, 4).add_(3.0);
  target[0][0].narrow(0, 12, 4).narrow(1, 12, 4).add_(2.0);
  const ReliabilityMasks m = reliability_masks(s.poses, s.disps, s.intrinsics, s.ii, s.jj, target);
  ASSERT_TRUE(s.valid[0][0].narrow(0, 4, 12).narrow(1, 4, 12).all().item<bool>());
  EXPECT_NEAR(m.flow_residual_norm[0][0][5][5].item<double>(), 6.0, 1e-6);
  EXPECT_EQ(m.edge[0][0].narrow(0, 4, 4).narrow(1, 4, 4).max().item<double>(), 0.0);
  EXPECT_EQ(m.edge[0][0].narrow(0, 12, 4).narrow(1, 12, 4).min().item<double>(), 1.0);
}

TEST(Reliability, OptionsAreChecked) {
  ReliabilityOptions bad;
  bad.tau_edge = 0.0;
  EXPECT_THROW(bad.check(), fslam::Error);
}

}  // namespace
}  // namespace fslam::ba
