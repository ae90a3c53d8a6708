// CorrBlock (stored volume + our lookup) against the composite, end to end from the feature maps.
#include "fslam/corr/corr_block.h"

#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include "corr_test_utils.h"
#include "fslam/corr/corr_reference.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::corr {
namespace {

using fslam::testing::relative_error;
using testing::random_coords;
using testing::random_normal;
using testing::Result;
using testing::run;

void compare_block(int64_t B, int64_t N, int64_t C, int64_t h, int64_t w, const std::vector<int64_t>& ii_v,
                   const std::vector<int64_t>& jj_v, const CorrOptions& options, at::ScalarType type, double tol_value,
                   double tol_grad, uint64_t seed) {
  const at::Tensor ii = at::tensor(ii_v, at::kLong), jj = at::tensor(jj_v, at::kLong);
  const int64_t E = ii.size(0);
  const at::Tensor fmaps = random_normal({B, N, C, h, w}, type, seed);
  const at::Tensor coords = random_coords({B, E}, h, w, 4.0, type, seed + 1);
  const at::Tensor grad_out = random_normal({B, E, options.channels(), h, w}, type, seed + 2);
  const Result ours = run([&](const at::Tensor& f, const at::Tensor& c) { return CorrBlock(f, ii, jj, options)(c); },
                          fmaps, coords, grad_out);
  const Result ref =
      run([&](const at::Tensor& f, const at::Tensor& c) { return reference_correlation(f, ii, jj, c, options); }, fmaps,
          coords, grad_out);
  ASSERT_EQ(ours.out.sizes(), (at::IntArrayRef{B, E, options.channels(), h, w}));
  EXPECT_LT(relative_error(ours.out, ref.out), tol_value);
  EXPECT_LT(relative_error(ours.fmaps, ref.fmaps), tol_grad);
  EXPECT_LT(relative_error(ours.coords, ref.coords), tol_grad);
}

TEST(CorrBlock, MatchesCompositeFloat64) {
  compare_block(2, 3, 8, 16, 24, {0, 1, 2, 0}, {1, 0, 1, 2}, CorrOptions{}, at::kDouble, 1e-12, 1e-10, 20);
}

TEST(CorrBlock, MatchesCompositeFloat32) {
  compare_block(1, 3, 16, 16, 16, {0, 1, 2}, {1, 2, 0}, CorrOptions{}, at::kFloat, 1e-5, 1e-4, 21);
}

TEST(CorrBlock, SingleEdgeSingleBatchInvSqrtScale) {
  CorrOptions options;
  options.scale = CorrScale::kInvSqrtDim;
  options.radius = 2;
  options.levels = 3;
  compare_block(1, 2, 9, 12, 20, {1}, {0}, options, at::kDouble, 1e-12, 1e-10, 22);
}

TEST(CorrBlock, VolumeIsTheScaledDotProduct) {
  const at::Tensor fmaps = random_normal({1, 2, 5, 8, 16}, at::kDouble, 23);
  const CorrBlock block(fmaps, at::tensor({0}, at::kLong), at::tensor({1}, at::kLong), CorrOptions{});
  const at::Tensor v = block.pyramid()[0];
  ASSERT_EQ(v.sizes(), (at::IntArrayRef{1, 8, 16, 8, 16}));
  // V[y, x, y2, x2] = <f0[:, y, x], f1[:, y2, x2]> / 16 at a few positions.
  for (const auto& [y, x, y2, x2] : std::vector<std::array<int64_t, 4>>{{0, 0, 7, 15}, {2, 3, 1, 1}, {7, 5, 0, 2}}) {
    const double expected =
        (fmaps[0][0].select(1, y).select(1, x) * fmaps[0][1].select(1, y2).select(1, x2)).sum().item<double>() / 16;
    EXPECT_NEAR(v[0][y][x][y2][x2].item<double>(), expected, 1e-12);
  }
  // Level 1 averages 2x2 blocks of level 0; sizes halve (floored) per level.
  EXPECT_NEAR(block.pyramid()[1][0][3][4][1][2].item<double>(),
              v[0][3][4].slice(0, 2, 4).slice(1, 4, 6).mean().item<double>(), 1e-12);
  EXPECT_EQ(block.pyramid()[1].sizes(), (at::IntArrayRef{1, 8, 16, 4, 8}));
  EXPECT_EQ(block.pyramid()[3].sizes(), (at::IntArrayRef{1, 8, 16, 1, 2}));
}

TEST(CorrBlock, GradientsMatchFiniteDifferences) {
  // The whole chain (matmul, pooling, our lookup backward) against central differences, as J^T·v.
  CorrOptions options;
  options.radius = 1;
  options.levels = 2;
  const at::Tensor ii = at::tensor({0, 1}, at::kLong), jj = at::tensor({1, 0}, at::kLong);
  const at::Tensor fmaps = random_normal({1, 2, 2, 4, 4}, at::kDouble, 24);
  const at::Tensor coords = random_coords({1, 2}, 4, 4, 2.0, at::kDouble, 25);
  const at::Tensor v = random_normal({1, 2, options.channels(), 4, 4}, at::kDouble, 26);
  const auto f_of_maps = [&](const at::Tensor& f) { return CorrBlock(f, ii, jj, options)(coords); };
  const auto f_of_coords = [&](const at::Tensor& c) { return CorrBlock(fmaps, ii, jj, options)(c); };
  const Result ours =
      run([&](const at::Tensor& f, const at::Tensor& c) { return CorrBlock(f, ii, jj, options)(c); }, fmaps, coords, v);
  const at::Tensor jt_v_maps = fslam::testing::numeric_jacobian(f_of_maps, fmaps).t().matmul(v.reshape(-1));
  const at::Tensor jt_v_coords = fslam::testing::numeric_jacobian(f_of_coords, coords).t().matmul(v.reshape(-1));
  EXPECT_LT(relative_error(ours.fmaps.reshape(-1), jt_v_maps), 1e-6);
  EXPECT_LT(relative_error(ours.coords.reshape(-1), jt_v_coords), 1e-6);
}

TEST(CorrBlock, NonContiguousMaps) {
  const int64_t B = 1, N = 2, C = 6, h = 16, w = 16;
  // Channels-last storage and a channel slice of a wider tensor.
  const at::Tensor wide = random_normal({B, N, h, w, 2 * C}, at::kDouble, 27).permute({0, 1, 4, 2, 3});
  const at::Tensor fmaps = wide.slice(2, 0, 2 * C, 2);
  ASSERT_FALSE(fmaps.is_contiguous());
  const at::Tensor ii = at::tensor({0, 1}, at::kLong), jj = at::tensor({1, 0}, at::kLong);
  const at::Tensor coords =
      random_coords({B, 2}, h, w, 3.0, at::kDouble, 28).transpose(2, 3).contiguous().transpose(2, 3);
  ASSERT_FALSE(coords.is_contiguous());
  const at::Tensor ours = CorrBlock(fmaps, ii, jj)(coords);
  const at::Tensor ref = reference_correlation(fmaps.contiguous(), ii, jj, coords.contiguous(), CorrOptions{});
  EXPECT_LT(relative_error(ours, ref), 1e-12);
}

TEST(CorrBlock, RejectsBadInput) {
  const at::Tensor fmaps = at::zeros({1, 3, 4, 16, 16});
  const at::Tensor ii = at::tensor({0, 1}, at::kLong), jj = at::tensor({1, 2}, at::kLong);
  EXPECT_NO_THROW(CorrBlock(fmaps, ii, jj));
  EXPECT_THROW(CorrBlock(fmaps[0], ii, jj), Error);
  EXPECT_THROW(CorrBlock(fmaps, ii.to(at::kFloat), jj), Error);
  EXPECT_THROW(CorrBlock(fmaps, ii, at::tensor({1}, at::kLong)), Error);
  EXPECT_THROW(CorrBlock(fmaps, ii, at::tensor({1, 3}, at::kLong)), Error);
  EXPECT_THROW(CorrBlock(fmaps, at::tensor({-1, 0}, at::kLong), jj), Error);
  EXPECT_THROW(CorrBlock(fmaps.to(at::kInt), ii, jj), Error);
  EXPECT_THROW(CorrBlock(at::zeros({1, 3, 4, 4, 16}), ii, jj), Error);  // 4 px cannot make 4 levels
  CorrOptions bad;
  bad.radius = -1;
  EXPECT_THROW(CorrBlock(fmaps, ii, jj, bad), Error);
  bad = CorrOptions{};
  bad.levels = 0;
  EXPECT_THROW(CorrBlock(fmaps, ii, jj, bad), Error);
  const CorrBlock block(fmaps, ii, jj);
  EXPECT_THROW(block(at::zeros({1, 2, 16, 16, 3})), Error);
  EXPECT_THROW(block(at::zeros({1, 3, 16, 16, 2})), Error);
  EXPECT_THROW(block(at::zeros({1, 2, 16, 16, 2}, at::kDouble)), Error);
  EXPECT_THROW(all_pairs_correlation(at::zeros({1, 4, 4, 4}), at::zeros({1, 4, 4, 5}), 1.0), Error);
  EXPECT_THROW(all_pairs_correlation(at::zeros({1, 4, 4, 4}), at::zeros({1, 4, 4, 4}, at::kDouble), 1.0), Error);
}

}  // namespace
}  // namespace fslam::corr
