// One iteration of the Hybrid Flow Network on a 6-frame clip with the training graph (18 edges).
#include "fslam/net/hybrid_flow_net.h"

#include <gtest/gtest.h>

#include "fslam/geom/se3.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::net {
namespace {

constexpr int64_t kFrames = 6, kHeight = 64, kWidth = 96;

// The band graph |i − j| ≤ 2, both directions: 18 edges for 6 frames.
std::pair<at::Tensor, at::Tensor> band_graph(int64_t n) {  // NOLINT: shared by the suites below
  std::vector<int64_t> ii, jj;
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t j = 0; j < n; ++j) {
      if (i != j && std::abs(i - j) <= 2) {
        ii.push_back(i);
        jj.push_back(j);
      }
    }
  }
  return {at::tensor(ii, at::kLong), at::tensor(jj, at::kLong)};
}

GraphState initial_state(const at::Tensor& ii, const at::Tensor& jj) {
  GraphState state;
  at::Tensor xi = at::zeros({1, kFrames, 6});
  xi.select(2, 0).copy_(0.05 * at::arange(kFrames, at::kFloat));
  state.poses = geom::se3::exp(xi);
  state.disps = at::ones({1, kFrames, kHeight / 8, kWidth / 8});
  state.intrinsics = at::tensor({60.0f, 60.0f, 47.5f, 31.5f}).div(8).repeat({1, kFrames, 1});
  state.ii = ii;
  state.jj = jj;
  return state;
}

TEST(HybridFlowNet, StepOnASixFrameClipRunsForwardAndBackwardWithoutNan) {
  at::manual_seed(0);
  HybridFlowNet net;
  const auto [ii, jj] = band_graph(kFrames);
  ASSERT_EQ(ii.size(0), 18);
  const at::Tensor images = at::randint(0, 256, {1, kFrames, 3, kHeight, kWidth}, at::kByte);
  const FrameFeatures features = net->encode(images);
  EXPECT_EQ(features.descriptor.sizes(), (at::IntArrayRef{1, kFrames, 128, kHeight / 8, kWidth / 8}));
  const corr::CorrBlock correlation(features.descriptor, ii, jj);

  GraphState state = initial_state(ii, jj);
  const at::Tensor fixed = state.poses.narrow(1, 0, 2).clone();
  at::Tensor loss = at::zeros({});
  for (int iteration = 0; iteration < 2; ++iteration) {
    const StepOutput out = net->step(state, correlation, features);
    EXPECT_EQ(out.target.sizes(), (at::IntArrayRef{1, 18, kHeight / 8, kWidth / 8, 2}));
    EXPECT_EQ(out.upmask.sizes(), (at::IntArrayRef{1, kFrames, 576, kHeight / 8, kWidth / 8}));
    EXPECT_TRUE(at::isfinite(out.target).all().item<bool>());
    EXPECT_TRUE(at::isfinite(state.poses).all().item<bool>());
    EXPECT_TRUE(at::isfinite(state.disps).all().item<bool>());
    EXPECT_EQ(state.mask.sizes(), (at::IntArrayRef{1, 18, 1, kHeight / 8, kWidth / 8}));
    EXPECT_FALSE(state.mask.requires_grad());
    loss = loss + state.disps.mean() + (out.target - out.coords).abs().mean();
  }
  // The BA keeps the gauge: the first two poses do not move.
  EXPECT_TRUE(at::equal(state.poses.narrow(1, 0, 2).detach(), fixed));
  (1e-3 * loss).backward();
  int64_t with_gradient = 0;
  for (const auto& item : net->named_parameters()) {
    if (!item.value().grad().defined()) continue;
    ++with_gradient;
    EXPECT_TRUE(at::isfinite(item.value().grad()).all().item<bool>()) << item.key();
  }
  EXPECT_GT(with_gradient, 0);
}

TEST(HybridFlowNet, RejectsAnIncompleteState) {
  HybridFlowNet net;
  const auto [ii, jj] = band_graph(kFrames);
  const FrameFeatures features = net->encode(at::zeros({1, kFrames, 3, kHeight, kWidth}, at::kByte));
  const corr::CorrBlock correlation(features.descriptor, ii, jj);
  GraphState state = initial_state(ii, jj);
  state.disps = at::Tensor();
  EXPECT_THROW(net->step(state, correlation, features), fslam::Error);
  EXPECT_THROW(parse_prior_kind("midas"), fslam::Error);
}

}  // namespace
}  // namespace fslam::net

namespace fslam::net {
namespace {

TEST(HybridFlowNet, FoundationStereoPriorFeedsDescriptorAndContextAndStaysFrozen) {
  at::manual_seed(1);
  HybridFlowNetOptions options;
  options.prior = PriorKind::kFoundationStereo;
  HybridFlowNet net(options);
  ASSERT_NE(net->prior_branch(), nullptr);
  const auto [ii, jj] = band_graph(3);
  const at::Tensor images = at::randint(0, 256, {1, 3, 3, 64, 64}, at::kByte);
  const FrameFeatures features = net->encode(images);
  EXPECT_EQ(features.descriptor.sizes(), (at::IntArrayRef{1, 3, 128, 8, 8}));
  EXPECT_EQ(features.hidden.sizes(), (at::IntArrayRef{1, 3, 128, 8, 8}));
  EXPECT_FALSE(features.hidden.requires_grad());     // the context comes from the frozen ContextNet
  EXPECT_TRUE(features.descriptor.requires_grad());  // the fusion and adaptation branch are trainable
  features.descriptor.abs().mean().backward();
  for (const auto& item : net->prior_branch()->named_parameters()) {
    EXPECT_FALSE(item.value().grad().defined()) << item.key();
  }
}

// The SLAM driver's two halves of encode() (descriptor for every frame, context for keyframes) give exactly what
// encode() gives, with and without the prior; the context of a frame does not depend on the others.
TEST(HybridFlowNet, EncodeInTwoHalvesIsEncode) {
  for (const PriorKind prior : {PriorKind::kNone, PriorKind::kFoundationStereo}) {
    at::manual_seed(2);
    HybridFlowNetOptions options;
    options.prior = prior;
    HybridFlowNet net(options);
    net->eval();
    const at::Tensor images = at::randint(0, 256, {1, 2, 3, 64, 64}, at::kByte);
    at::NoGradGuard no_grad;
    const FrameFeatures whole = net->encode(images);
    const DescriptorEncoding half = net->encode_descriptor(images);
    const auto [hidden, input] = net->encode_context(images, half);
    EXPECT_TRUE(at::equal(half.descriptor, whole.descriptor)) << prior_kind_name(prior);
    EXPECT_TRUE(at::equal(hidden, whole.hidden)) << prior_kind_name(prior);
    EXPECT_TRUE(at::equal(input, whole.input)) << prior_kind_name(prior);
    const DescriptorEncoding second = net->encode_descriptor(images.narrow(1, 1, 1));
    const at::Tensor alone = net->encode_context(images.narrow(1, 1, 1), second).first[0][0];
    EXPECT_LT((alone - whole.hidden[0][1]).abs().max().item<double>(), 1e-4) << prior_kind_name(prior);
  }
}

}  // namespace
}  // namespace fslam::net
