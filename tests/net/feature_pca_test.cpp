// pca_rgb: on features built from three known, uncorrelated maps along orthogonal channel directions, each colour
// channel reproduces one map (largest variance → red), whatever rotation mixes the channels.
#include "fslam/net/feature_pca.h"

#include <gtest/gtest.h>

#include "fslam/util/check.h"

namespace fslam::net {
namespace {

double correlation(const at::Tensor& a, const at::Tensor& b) {
  const at::Tensor x = a.to(at::kDouble).flatten() - a.to(at::kDouble).mean();
  const at::Tensor y = b.to(at::kDouble).flatten() - b.to(at::kDouble).mean();
  return (x * y).sum().item<double>() / std::sqrt((x * x).sum().item<double>() * (y * y).sum().item<double>());
}

TEST(FeaturePca, ColoursAreThePrincipalMapsInOrderOfVariance) {
  at::manual_seed(3);
  const int64_t C = 16, H = 40, W = 60;
  const at::Tensor y = at::arange(H, at::kDouble).view({H, 1}).expand({H, W});
  const at::Tensor x = at::arange(W, at::kDouble).view({1, W}).expand({H, W});
  // Zero-mean, mutually orthogonal maps (whole periods of sines) with variances 9 : 4 : 1.
  const double pi = 3.14159265358979323846;
  const std::vector<at::Tensor> maps = {3.0 * at::sin(2 * pi * x / W), 2.0 * at::sin(2 * pi * y / H),
                                        1.0 * at::sin(4 * pi * x / W) * at::sin(4 * pi * y / H)};
  at::Tensor directions = std::get<0>(at::linalg_qr(at::randn({C, 3}, at::kDouble)));  // orthonormal columns
  at::Tensor features = 5.0 + 0.001 * at::randn({C, H, W}, at::kDouble);               // an offset, a little noise
  for (int64_t k = 0; k < 3; ++k) features = features + directions.select(1, k).view({C, 1, 1}) * maps[k];

  const at::Tensor rgb = pca_rgb(features.to(at::kFloat));
  ASSERT_EQ(rgb.sizes(), (at::IntArrayRef{H, W, 3}));
  ASSERT_EQ(rgb.scalar_type(), at::kByte);
  for (int64_t k = 0; k < 3; ++k) {
    // Up to the sign of the component and the 1..99 % clipping of the colour scale.
    EXPECT_GT(std::abs(correlation(rgb.select(2, k), maps[k])), 0.97) << "channel " << k;
  }
  EXPECT_EQ(rgb.min().item<int64_t>(), 0);
  EXPECT_EQ(rgb.max().item<int64_t>(), 255);
  // A constant offset of the features does not change the colours (beyond float32 rounding: ±1 level).
  const at::Tensor shifted = pca_rgb((features + 3.0).to(at::kFloat));
  EXPECT_LE((shifted.to(at::kInt) - rgb.to(at::kInt)).abs().max().item<int64_t>(), 1);
}

TEST(FeaturePca, ConstantAndFewChannelFeaturesAreGreyAndBadInputThrows) {
  const at::Tensor constant = pca_rgb(at::full({8, 4, 5}, 2.5));
  EXPECT_TRUE((constant == 128).all().item<bool>());
  const at::Tensor one_channel = pca_rgb(at::arange(20, at::kFloat).view({1, 4, 5}));
  EXPECT_EQ(one_channel.select(2, 0).max().item<int64_t>(), 255);
  EXPECT_TRUE((one_channel.select(2, 1) == 128).all().item<bool>());
  EXPECT_THROW(pca_rgb(at::zeros({4, 5})), Error);
  EXPECT_THROW(pca_rgb(at::zeros({3, 4, 5}, at::kInt)), Error);
  EXPECT_THROW(pca_rgb(at::full({3, 4, 5}, std::nan(""))), Error);
}

}  // namespace
}  // namespace fslam::net
