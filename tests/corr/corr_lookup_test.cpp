// corr_lookup (our kernel) against the grid_sample composite: values, gradients to volume and coordinates.
#include "fslam/corr/corr_lookup.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <cmath>
#include <limits>

#include "corr_test_utils.h"
#include "fslam/corr/corr_reference.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::corr {
namespace {

using fslam::testing::relative_error;
using testing::random_coords;
using testing::random_normal;

struct Grads {
  at::Tensor out, volume, coords;
};

template <typename F>
Grads run(F&& lookup, const at::Tensor& volume, const at::Tensor& coords, const at::Tensor& grad_out) {
  const at::Tensor v = volume.detach().requires_grad_(true), c = coords.detach().requires_grad_(true);
  const at::Tensor out = lookup(v, c);
  const auto grads = torch::autograd::grad({out}, {v, c}, {grad_out});
  return {out.detach(), grads[0], grads[1]};
}

void compare(const at::Tensor& volume, const at::Tensor& coords, int64_t radius, double tol_value, double tol_grad) {
  const int64_t M = volume.size(0), h = volume.size(1), w = volume.size(2), D = 2 * radius + 1;
  const at::Tensor grad_out = random_normal({M, D * D, h, w}, volume.scalar_type(), 99);
  const Grads ours = run([&](const at::Tensor& v, const at::Tensor& c) { return corr_lookup(v, c, radius); }, volume,
                         coords, grad_out);
  const Grads ref = run([&](const at::Tensor& v, const at::Tensor& c) { return reference_lookup(v, c, radius); },
                        volume, coords, grad_out);
  ASSERT_EQ(ours.out.sizes(), ref.out.sizes());
  EXPECT_LT(relative_error(ours.out, ref.out), tol_value);
  EXPECT_LT(relative_error(ours.volume, ref.volume), tol_grad);
  EXPECT_LT(relative_error(ours.coords, ref.coords), tol_grad);
  // The samples are not all zero and some fall outside (the test would be weak otherwise).
  EXPECT_GT(ours.out.abs().max().item<double>(), 0.1);
}

TEST(CorrLookup, MatchesCompositeFloat64) {
  const at::Tensor volume = random_normal({3, 5, 6, 7, 9}, at::kDouble, 1);
  const at::Tensor coords = random_coords({3}, 5, 6, 4.0, at::kDouble, 2);
  compare(volume, coords, 3, 1e-12, 1e-11);
  compare(volume, coords, 0, 1e-12, 1e-11);
  compare(volume, coords, 1, 1e-12, 1e-11);
}

TEST(CorrLookup, MatchesCompositeFloat32) {
  const at::Tensor volume = random_normal({2, 8, 8, 8, 8}, at::kFloat, 3);
  const at::Tensor coords = random_coords({2}, 8, 8, 5.0, at::kFloat, 4);
  compare(volume, coords, 3, 1e-5, 1e-4);
}

TEST(CorrLookup, CoordinatesOnTheBorderAndFarOutside) {
  const int64_t M = 1, h = 4, w = 5, h2 = 6, w2 = 7, r = 2;
  const at::Tensor volume = random_normal({M, h, w, h2, w2}, at::kDouble, 5);
  // Exact border positions, positions whose window straddles the border, and positions far away.
  const std::vector<std::pair<double, double>> points = {
      {0, 0},      {w2 - 1, h2 - 1}, {0, h2 - 1},   {w2 - 1, 0},    {-r - 1, 2}, {w2 + r, 3},    {2, -r - 1},
      {3, h2 + r}, {-0.5, -0.5},     {w2 - 0.5, 2}, {-1e6, 3},      {3, 1e9},    {-2.25, 7.75},  {6.5, -2.5},
      {1.5, 2.5},  {-r - 1.5, 1},    {0.25, 0.75},  {w2 + 0.1, -1}, {1e7, -1e7}, {-0.999, 5.999}};
  at::Tensor coords = at::zeros({M, h, w, 2}, at::kDouble);
  for (int64_t k = 0; k < h * w; ++k) {
    const auto& [x, y] = points[k % points.size()];
    coords.view({-1, 2})[k][0] = x;
    coords.view({-1, 2})[k][1] = y;
  }
  const at::Tensor grad_out = random_normal({M, (2 * r + 1) * (2 * r + 1), h, w}, at::kDouble, 6);
  const Grads ours =
      run([&](const at::Tensor& v, const at::Tensor& c) { return corr_lookup(v, c, r); }, volume, coords, grad_out);
  const Grads ref = run([&](const at::Tensor& v, const at::Tensor& c) { return reference_lookup(v, c, r); }, volume,
                        coords, grad_out);
  EXPECT_LT(relative_error(ours.out, ref.out), 1e-10);
  EXPECT_LT(relative_error(ours.volume, ref.volume), 1e-10);
  // Coordinate gradients: only where no coordinate is an integer (there the derivative is one-sided, and the
  // composite's normalisation round trip may pick the other side).
  const at::Tensor fractional = ((coords - coords.round()).abs() > 1e-3).all(-1);
  const at::Tensor mask = fractional.unsqueeze(-1).expand_as(coords);
  EXPECT_GT(fractional.sum().item<int64_t>(), 5);
  EXPECT_LT(relative_error(ours.coords.masked_select(mask), ref.coords.masked_select(mask)), 1e-10);
  // Far-away samples read nothing.
  const at::Tensor far = (coords.abs() > 1e5).any(-1);
  EXPECT_EQ(ours.out.permute({0, 2, 3, 1}).index({far}).abs().max().item<double>(), 0.0);
}

TEST(CorrLookup, ChannelOrderIsXOffsetMajor) {
  // At an integer position the window reads the volume directly: channel (dx + r)·D + (dy + r) = V[y + dy, x + dx].
  const int64_t r = 1, D = 3;
  const at::Tensor volume = random_normal({1, 1, 1, 5, 6}, at::kDouble, 7);
  const at::Tensor coords = at::tensor({3.0, 2.0}, at::kDouble).view({1, 1, 1, 2});
  const at::Tensor out = corr_lookup(volume, coords, r);
  for (int64_t dx = -r; dx <= r; ++dx) {
    for (int64_t dy = -r; dy <= r; ++dy) {
      EXPECT_DOUBLE_EQ(out[0][(dx + r) * D + (dy + r)][0][0].item<double>(),
                       volume[0][0][0][2 + dy][3 + dx].item<double>());
    }
  }
}

TEST(CorrLookup, NonContiguousInputs) {
  const int64_t M = 2, h = 4, w = 6, h2 = 5, w2 = 7;
  const at::Tensor volume = random_normal({M, h2, w2, h, w}, at::kDouble, 8).permute({0, 3, 4, 1, 2});
  const at::Tensor coords =
      random_coords({M}, h, w, 3.0, at::kDouble, 9).permute({0, 3, 1, 2}).contiguous().permute({0, 2, 3, 1});
  ASSERT_FALSE(volume.is_contiguous());
  ASSERT_FALSE(coords.is_contiguous());
  compare(volume, coords, 2, 1e-12, 1e-11);
}

TEST(CorrLookup, NonFiniteCoordinatesReadZero) {
  const at::Tensor volume = random_normal({1, 1, 3, 4, 4}, at::kFloat, 10);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  // NaN, ±inf, and finite values beyond the range of an integer conversion.
  const at::Tensor coords =
      at::tensor({nan, 1.0, inf, -inf, 1e30, -1e30}, at::kFloat).view({1, 1, 3, 2}).requires_grad_(true);
  const at::Tensor out = corr_lookup(volume, coords, 3);
  EXPECT_EQ(out.abs().max().item<double>(), 0.0);
  const auto grads = torch::autograd::grad({out.sum()}, {coords});
  EXPECT_EQ(grads[0].abs().max().item<double>(), 0.0);
}

TEST(CorrLookup, BackwardIsDeterministicAcrossThreadCounts) {
  const at::Tensor volume = random_normal({2, 8, 8, 8, 8}, at::kFloat, 11);
  const at::Tensor coords = random_coords({2}, 8, 8, 3.0, at::kFloat, 12);
  const at::Tensor grad_out = random_normal({2, 49, 8, 8}, at::kFloat, 13);
  auto once = [&] {
    return run([](const at::Tensor& v, const at::Tensor& c) { return corr_lookup(v, c, 3); }, volume, coords, grad_out);
  };
  const int threads = at::get_num_threads();
  at::set_num_threads(1);
  const Grads a = once();
  at::set_num_threads(std::max(2, threads));
  const Grads b = once();
  at::set_num_threads(threads);
  EXPECT_TRUE(at::equal(a.out, b.out));
  EXPECT_TRUE(at::equal(a.volume, b.volume));
  EXPECT_TRUE(at::equal(a.coords, b.coords));
}

TEST(CorrLookup, PyramidMatchesPerLevelComposite) {
  // corr_lookup_pyramid: level l at coords / 2^l into channels [l·D², (l+1)·D²); coordinate gradients summed.
  const int64_t M = 2, h = 6, w = 8, r = 2, D = 2 * r + 1;
  std::vector<at::Tensor> levels;
  for (int64_t l = 0; l < 3; ++l) levels.push_back(random_normal({M, h, w, 12 >> l, 16 >> l}, at::kDouble, 60 + l));
  const at::Tensor coords = random_coords({M}, h, w, 4.0, at::kDouble, 64);
  const at::Tensor grad_out = random_normal({M, 3 * D * D, h, w}, at::kDouble, 65);
  std::vector<at::Tensor> leaves, ref_leaves;
  for (const at::Tensor& level : levels) {
    leaves.push_back(level.detach().requires_grad_(true));
    ref_leaves.push_back(level.detach().requires_grad_(true));
  }
  const at::Tensor c = coords.detach().requires_grad_(true), c_ref = coords.detach().requires_grad_(true);
  const at::Tensor out = corr_lookup_pyramid(leaves, c, r);
  std::vector<at::Tensor> parts;
  for (int64_t l = 0; l < 3; ++l) parts.push_back(reference_lookup(ref_leaves[l], c_ref / double(1 << l), r));
  const at::Tensor ref = at::cat(parts, 1);
  EXPECT_LT(relative_error(out, ref), 1e-12);
  std::vector<at::Tensor> inputs = leaves, ref_inputs = ref_leaves;
  inputs.push_back(c);
  ref_inputs.push_back(c_ref);
  const auto grads = torch::autograd::grad({out}, inputs, {grad_out});
  const auto ref_grads = torch::autograd::grad({ref}, ref_inputs, {grad_out});
  for (size_t k = 0; k < grads.size(); ++k) EXPECT_LT(relative_error(grads[k], ref_grads[k]), 1e-10) << k;
}

TEST(CorrLookup, RejectsBadInput) {
  const at::Tensor volume = at::zeros({2, 3, 4, 5, 6});
  const at::Tensor coords = at::zeros({2, 3, 4, 2});
  EXPECT_NO_THROW(corr_lookup(volume, coords, 3));
  EXPECT_THROW(corr_lookup(volume, coords, -1), Error);
  EXPECT_THROW(corr_lookup(volume.flatten(0, 1), coords, 3), Error);
  EXPECT_THROW(corr_lookup(volume, at::zeros({2, 3, 5, 2}), 3), Error);
  EXPECT_THROW(corr_lookup(volume, at::zeros({2, 3, 4, 3}), 3), Error);
  EXPECT_THROW(corr_lookup(volume, at::zeros({1, 3, 4, 2}), 3), Error);
  EXPECT_THROW(corr_lookup(volume, coords.to(at::kDouble), 3), Error);
  EXPECT_THROW(corr_lookup(volume, coords.to(at::kInt), 3), Error);
  EXPECT_THROW(corr_lookup(volume.to(at::kInt), coords, 3), Error);
  EXPECT_THROW(corr_lookup(at::Tensor(), coords, 3), Error);
  EXPECT_THROW(corr_lookup(at::zeros({2, 3, 4, 0, 6}), coords, 3), Error);
  EXPECT_THROW(corr_lookup_pyramid({}, coords, 3), Error);
  EXPECT_THROW(corr_lookup_pyramid({volume, at::zeros({2, 3, 4, 2, 3}, at::kDouble)}, coords, 3), Error);
  EXPECT_THROW(corr_lookup_pyramid({volume, at::zeros({1, 3, 4, 2, 3})}, coords, 3), Error);
}

}  // namespace
}  // namespace fslam::corr
