// PriorBranch: half-resolution wrapper shapes, consistency with the full-scale features, frozen semantics.
#include "fslam/net/prior/prior_branch.h"

#include <gtest/gtest.h>

#include "fslam/util/check.h"
#include "prior_test_support.h"

namespace fslam {
namespace {

using net::prior::PriorBranch;

// A smooth synthetic RGB image in 0..255, [1, 3, H, W] uint8.
at::Tensor test_image(int64_t H, int64_t W) {
  at::Tensor y = at::arange(H, at::kDouble).view({1, 1, H, 1});
  at::Tensor x = at::arange(W, at::kDouble).view({1, 1, 1, W});
  at::Tensor c = at::arange(3, at::kDouble).view({1, 3, 1, 1});
  at::Tensor v = 127.5 + 127.5 * at::sin(0.05 * x + 0.07 * y + 1.3 * c) * at::cos(0.03 * x - 0.02 * y);
  return at::round(v).clamp(0, 255).to(at::kByte);
}

class PriorBranchTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    branch_ = new PriorBranch();
    testing::fill_by_weight_rule(*branch_);
  }
  static void TearDownTestSuite() {
    delete branch_;
    branch_ = nullptr;
  }
  static PriorBranch* branch_;
};
PriorBranch* PriorBranchTest::branch_ = nullptr;

TEST_F(PriorBranchTest, ShapesAt384x512AndAgreementWithTheHalfResolutionFeatures) {
  const at::Tensor image = test_image(384, 512);
  const auto out = branch_->forward(image);
  EXPECT_EQ(out.features.sizes(), (std::vector<int64_t>{1, 128, 48, 64}));
  EXPECT_EQ(out.hidden.sizes(), (std::vector<int64_t>{1, 128, 48, 64}));
  EXPECT_EQ(out.context.sizes(), (std::vector<int64_t>{1, 128, 48, 64}));
  EXPECT_FALSE(out.spatial_attention.defined());
  EXPECT_TRUE(at::isfinite(out.features).all().item<bool>());
  EXPECT_LE(out.hidden.abs().max().item<double>(), 1.0);
  EXPECT_GE(out.context.min().item<double>(), 0.0);

  // 2×2 means by hand give the half-resolution input.
  const at::Tensor f = image.to(at::kDouble);
  at::Tensor half = (f.slice(2, 0, 384, 2).slice(3, 0, 512, 2) + f.slice(2, 1, 384, 2).slice(3, 0, 512, 2) +
                     f.slice(2, 0, 384, 2).slice(3, 1, 512, 2) + f.slice(2, 1, 384, 2).slice(3, 1, 512, 2)) /
                    4.0;
  const auto full = branch_->features(half.to(at::kFloat));
  EXPECT_EQ(full.feature.x4.sizes(), out.features.sizes());
  const double scale = out.features.abs().max().item<double>();
  EXPECT_LT((full.feature.x4 - out.features).abs().max().item<double>(), 1e-5 * scale);
  EXPECT_LT((at::tanh(full.cnet.hidden[0]) - out.hidden).abs().max().item<double>(), 1e-5);
  EXPECT_EQ(full.cnet.hidden[1].sizes(), (std::vector<int64_t>{1, 128, 24, 32}));
  EXPECT_EQ(full.cnet.context[2].sizes(), (std::vector<int64_t>{1, 128, 12, 16}));
  EXPECT_EQ(full.feature.vit_feat.sizes(), (std::vector<int64_t>{1, 32, 48, 64}));
}

// 248×328: half 124×164, padded to 128×192 (top 0, bottom 4, left 12, right 16); the reference pads by clamped
// indices, runs the full-scale features and crops the 1/4 maps at (0, 3).
TEST_F(PriorBranchTest, SizesNotDividingBy64ArePaddedByReplicationAndCroppedBack) {
  const auto pad = net::prior::PriorPadding::for_half_size(124, 164);
  EXPECT_EQ(std::vector<int64_t>({pad.top, pad.bottom, pad.left, pad.right}), std::vector<int64_t>({0, 4, 12, 16}));
  const auto tum = net::prior::PriorPadding::for_half_size(120, 160);  // 240×320, DROID-SLAM's TUM size
  EXPECT_EQ(std::vector<int64_t>({tum.top, tum.bottom, tum.left, tum.right}), std::vector<int64_t>({4, 4, 0, 0}));

  const at::Tensor image = test_image(248, 328);
  const auto out = branch_->forward(image);
  EXPECT_EQ(out.features.sizes(), (std::vector<int64_t>{1, 128, 31, 41}));
  EXPECT_EQ(out.context.sizes(), (std::vector<int64_t>{1, 128, 31, 41}));

  const at::Tensor half = at::avg_pool2d(image.to(at::kFloat), {2, 2}, {2, 2});
  const at::Tensor rows = at::clamp(at::arange(0, 128, at::kLong), 0, 123);
  const at::Tensor cols = at::clamp(at::arange(-12, 180, at::kLong), 0, 163);
  const at::Tensor padded = half.index_select(2, rows).index_select(3, cols);
  const auto full = branch_->features(padded);
  const auto crop = [](const at::Tensor& t) { return t.narrow(2, 0, 31).narrow(3, 3, 41); };
  const double scale = out.features.abs().max().item<double>();
  EXPECT_LT((crop(full.feature.x4) - out.features).abs().max().item<double>(), 1e-5 * scale);
  EXPECT_LT((crop(at::tanh(full.cnet.hidden[0])) - out.hidden).abs().max().item<double>(), 1e-5);
  const double context_scale = out.context.abs().max().item<double>();
  EXPECT_LT((crop(at::relu(full.cnet.context[0])) - out.context).abs().max().item<double>(), 1e-5 * context_scale);
}

TEST_F(PriorBranchTest, FrozenNoGradientsNoGraph) {
  branch_->train(true);
  EXPECT_FALSE(branch_->is_training());
  for (const auto& p : branch_->parameters()) ASSERT_FALSE(p.requires_grad());

  const at::Tensor image = test_image(128, 128).to(at::kFloat).requires_grad_(true);
  const auto out = branch_->forward(image);
  // The same image as uint8 gives the same result.
  EXPECT_TRUE(branch_->forward(test_image(128, 128)).features.equal(out.features));
  EXPECT_FALSE(out.features.requires_grad());
  EXPECT_FALSE(out.context.requires_grad());
  EXPECT_EQ(out.features.grad_fn(), nullptr);
  EXPECT_EQ(out.hidden.grad_fn(), nullptr);

  // Something downstream trains on the prior's outputs: only its own weight receives a gradient.
  at::Tensor w = at::randn({8, 128, 1, 1}, at::kFloat).requires_grad_(true);
  at::Tensor loss = at::conv2d(at::cat({out.features, out.context, out.hidden}, 0), w).square().mean();
  loss.backward();
  ASSERT_TRUE(w.grad().defined());
  EXPECT_GT(w.grad().abs().sum().item<double>(), 0.0);
  for (const auto& p : branch_->named_parameters()) EXPECT_FALSE(p.value().grad().defined()) << p.key();
  EXPECT_FALSE(image.grad().defined());
}

TEST_F(PriorBranchTest, RejectsBadInput) {
  EXPECT_THROW(branch_->forward(at::zeros({1, 3, 100, 128})), Error);
  EXPECT_THROW(branch_->forward(at::zeros({1, 1, 128, 128})), Error);
  EXPECT_THROW(branch_->forward(at::zeros({1, 3, 128, 128}, at::kInt)), Error);
}

// Utils.get_resize_keep_aspect_ratio(H, W, divider=112, max 1344), values worked out by hand from its formula.
TEST(PriorFeatureNet, VitInputSize) {
  using net::prior::FeatureNet;
  using Size = std::pair<int64_t, int64_t>;
  EXPECT_EQ(FeatureNet::vit_input_size(192, 256), Size(224, 336));
  EXPECT_EQ(FeatureNet::vit_input_size(384, 512), Size(448, 560));
  EXPECT_EQ(FeatureNet::vit_input_size(224, 224), Size(224, 224));
  EXPECT_EQ(FeatureNet::vit_input_size(96, 1280), Size(112, 1344));
  // Above 1344: 1456 × 672 → the long side 1344, the other ceil(672·1344/1456 / 112)·112 = 672.
  EXPECT_EQ(FeatureNet::vit_input_size(1440, 640), Size(1344, 672));
  // 1568 × 1456 → H = 1344, W = ceil(1456·1344/1568 / 112)·112 = ceil(11.14)·112 = 1344.
  EXPECT_EQ(FeatureNet::vit_input_size(1536, 1440), Size(1344, 1344));
}

TEST(PriorBranchAttention, CamScalesTheContextAndSamGivesAMap) {
  net::prior::PriorBranchOptions options;
  options.attention = true;
  PriorBranch branch(options);
  testing::fill_by_weight_rule(branch);
  const auto out = branch.forward(test_image(128, 128));
  ASSERT_TRUE(out.spatial_attention.defined());
  EXPECT_EQ(out.spatial_attention.sizes(), (std::vector<int64_t>{1, 1, 16, 16}));
  // Against the attention written out with the checkpoint's weights: cam(x) = σ(fc(avg x) + fc(max x)),
  // context = cam(x)·x with x = relu(raw context); sam = σ(conv7×7([mean_c, max_c])) of that context.
  const auto full = branch.features(at::avg_pool2d(test_image(128, 128).to(at::kFloat), {2, 2}, {2, 2}));
  auto params = branch.named_parameters();
  const at::Tensor fc0 = params["cam.fc.0.weight"], fc2 = params["cam.fc.2.weight"];
  const at::Tensor sam = params["sam.samconv.weight"];
  auto fc = [&](const at::Tensor& t) { return at::conv2d(at::relu(at::conv2d(t, fc0)), fc2); };
  const at::Tensor x = at::relu(full.cnet.context[0]);
  const at::Tensor cam = at::sigmoid(fc(x.mean({2, 3}, true)) + fc(x.amax({2, 3}, true)));
  const at::Tensor ctx = cam * x;
  const at::Tensor att = at::sigmoid(at::conv2d(at::cat({ctx.mean(1, true), ctx.amax(1, true)}, 1), sam, {}, 1, 3));
  EXPECT_LT((out.context - ctx).abs().max().item<double>(), 1e-5 * x.abs().max().item<double>());
  EXPECT_LT((out.spatial_attention - att).abs().max().item<double>(), 1e-5);
}

}  // namespace
}  // namespace fslam
