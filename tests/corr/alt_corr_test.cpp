// AltCorrBlock (memory-efficient: no stored volume) against the composite, values and gradients.
#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include "corr_test_utils.h"
#include "fslam/corr/alt_corr_block.h"
#include "fslam/corr/corr_block.h"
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

struct Case {
  int64_t B, N, C, h, w;
  std::vector<int64_t> ii, jj;
  CorrOptions options;
};

void compare_alt(const Case& k, at::ScalarType type, double tol_value, double tol_grad, uint64_t seed,
                 bool non_contiguous = false) {
  const at::Tensor ii = at::tensor(k.ii, at::kLong), jj = at::tensor(k.jj, at::kLong);
  const int64_t E = ii.size(0);
  at::Tensor fmaps = random_normal({k.B, k.N, k.C, k.h, k.w}, type, seed);
  at::Tensor coords = random_coords({k.B, E}, k.h, k.w, 4.0, type, seed + 1);
  if (non_contiguous) {
    fmaps = fmaps.transpose(3, 4).contiguous().transpose(3, 4);
    coords = coords.permute({4, 0, 1, 2, 3}).contiguous().permute({1, 2, 3, 4, 0});
    ASSERT_FALSE(fmaps.is_contiguous());
    ASSERT_FALSE(coords.is_contiguous());
  }
  const at::Tensor grad_out = random_normal({k.B, E, k.options.channels(), k.h, k.w}, type, seed + 2);
  const Result ours =
      run([&](const at::Tensor& f, const at::Tensor& c) { return AltCorrBlock(f, k.options)(c, ii, jj); }, fmaps,
          coords, grad_out);
  const Result ref =
      run([&](const at::Tensor& f, const at::Tensor& c) { return reference_correlation(f, ii, jj, c, k.options); },
          fmaps, coords, grad_out);
  ASSERT_EQ(ours.out.sizes(), ref.out.sizes());
  EXPECT_LT(relative_error(ours.out, ref.out), tol_value);
  EXPECT_LT(relative_error(ours.fmaps, ref.fmaps), tol_grad);
  EXPECT_LT(relative_error(ours.coords, ref.coords), tol_grad);
  EXPECT_GT(ours.out.abs().max().item<double>(), 0.1);
}

// Several edges share first and second frames, so both gradient gathers sum over edges.
const Case kShared{2, 3, 10, 16, 24, {0, 0, 1, 2, 1}, {1, 2, 0, 0, 2}, CorrOptions{}};

TEST(AltCorrBlock, MatchesCompositeFloat64) {
  compare_alt(kShared, at::kDouble, 1e-12, 1e-10, 30);
}

TEST(AltCorrBlock, MatchesCompositeFloat32) {
  compare_alt({1, 3, 16, 16, 16, {0, 1, 2, 0}, {1, 2, 0, 2}, CorrOptions{}}, at::kFloat, 1e-5, 1e-4, 31);
}

TEST(AltCorrBlock, SingleEdgeSingleBatchInvSqrtScale) {
  CorrOptions options;
  options.scale = CorrScale::kInvSqrtDim;
  options.radius = 2;
  options.levels = 3;
  compare_alt({1, 2, 7, 12, 20, {1}, {0}, options}, at::kDouble, 1e-12, 1e-10, 32);
}

TEST(AltCorrBlock, RadiusZeroAndOneLevel) {
  CorrOptions options;
  options.radius = 0;
  options.levels = 1;
  compare_alt({1, 2, 4, 6, 7, {0, 1}, {1, 0}, options}, at::kDouble, 1e-12, 1e-10, 33);
}

TEST(AltCorrBlock, NonContiguousInputs) {
  compare_alt(kShared, at::kDouble, 1e-12, 1e-10, 34, true);
}

TEST(AltCorrBlock, AgreesWithStoredVolumeKernel) {
  const at::Tensor ii = at::tensor(kShared.ii, at::kLong), jj = at::tensor(kShared.jj, at::kLong);
  const at::Tensor fmaps = random_normal({2, 3, 10, 16, 24}, at::kDouble, 35);
  const at::Tensor coords = random_coords({2, 5}, 16, 24, 6.0, at::kDouble, 36);
  EXPECT_LT(relative_error(AltCorrBlock(fmaps)(coords, ii, jj), CorrBlock(fmaps, ii, jj)(coords)), 1e-12);
}

TEST(AltCorrBlock, BackwardIsDeterministicAcrossThreadCounts) {
  const at::Tensor ii = at::tensor(kShared.ii, at::kLong), jj = at::tensor(kShared.jj, at::kLong);
  const at::Tensor fmaps = random_normal({2, 3, 10, 16, 24}, at::kFloat, 37);
  const at::Tensor coords = random_coords({2, 5}, 16, 24, 4.0, at::kFloat, 38);
  const at::Tensor grad_out = random_normal({2, 5, 196, 16, 24}, at::kFloat, 39);
  auto once = [&] {
    return run([&](const at::Tensor& f, const at::Tensor& c) { return AltCorrBlock(f)(c, ii, jj); }, fmaps, coords,
               grad_out);
  };
  const int threads = at::get_num_threads();
  at::set_num_threads(1);
  const Result a = once();
  at::set_num_threads(std::max(2, threads));
  const Result b = once();
  at::set_num_threads(threads);
  EXPECT_TRUE(at::equal(a.out, b.out));
  EXPECT_TRUE(at::equal(a.fmaps, b.fmaps));
  EXPECT_TRUE(at::equal(a.coords, b.coords));
}

TEST(AltCorrBlock, PackedPyramidLayout) {
  const at::Tensor fmaps = random_normal({1, 2, 3, 8, 12}, at::kDouble, 40);
  const at::Tensor pooled = pack_pyramid(fmaps, 3);
  ASSERT_EQ(pooled.sizes(), (at::IntArrayRef{1, 2, 8 * 12 + 4 * 6 + 2 * 3, 3}));
  // Level 1 pixel (y, x) = (1, 2) of frame 1 = mean of the 2x2 block at (2..3, 4..5); it sits at 96 + 1·6 + 2.
  const at::Tensor expected = fmaps[0][1].slice(1, 2, 4).slice(2, 4, 6).mean({1, 2});
  EXPECT_LT(relative_error(pooled[0][1][96 + 6 + 2], expected), 1e-14);
}

TEST(AltCorrBlock, RejectsBadInput) {
  const at::Tensor fmaps = at::zeros({1, 3, 4, 16, 16});
  const at::Tensor ii = at::tensor({0, 1}, at::kLong), jj = at::tensor({1, 2}, at::kLong);
  const at::Tensor coords = at::zeros({1, 2, 16, 16, 2});
  const AltCorrBlock block(fmaps);
  EXPECT_NO_THROW(block(coords, ii, jj));
  EXPECT_THROW(block(coords, ii, at::tensor({1, 3}, at::kLong)), Error);
  EXPECT_THROW(block(coords, ii, at::tensor({1}, at::kLong)), Error);
  EXPECT_THROW(block(coords, ii.to(at::kInt), jj), Error);
  EXPECT_THROW(block(at::zeros({1, 3, 16, 16, 2}), ii, jj), Error);
  EXPECT_THROW(block(at::zeros({1, 2, 16, 15, 2}), ii, jj), Error);
  EXPECT_THROW(block(coords.to(at::kDouble), ii, jj), Error);
  CorrOptions bad;
  bad.radius = -2;
  EXPECT_THROW(AltCorrBlock(fmaps, bad), Error);
  EXPECT_THROW(alt_corr_lookup(fmaps, block.pooled(), coords, ii, jj, bad), Error);
  EXPECT_THROW(alt_corr_lookup(fmaps, block.pooled().slice(2, 0, 10), coords, ii, jj, CorrOptions{}), Error);
  EXPECT_THROW(alt_corr_lookup(fmaps.to(at::kDouble), block.pooled(), coords.to(at::kDouble), ii, jj, CorrOptions{}),
               Error);
  EXPECT_THROW(AltCorrBlock(at::zeros({3, 4, 16, 16})), Error);
  EXPECT_THROW(AltCorrBlock(at::zeros({1, 3, 4, 16, 4})), Error);  // too small for 4 levels
  EXPECT_THROW(AltCorrBlock(at::zeros({1, 3, 4, 16, 16}, at::kInt)), Error);
}

}  // namespace
}  // namespace fslam::corr
