// The convolution FLOP counter against the multiply-adds of convolutions written out by hand.
#include "fslam/net/convolution_flops.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

namespace fslam::net {
namespace {

TEST(ConvolutionFlopCounter, CountsForwardAndEachRequestedGradientOfAStridedGroupedConvolution) {
  // [2, 4, 10, 12] → 6 channels, 3×3, stride 2, padding 1, 2 groups: output [2, 6, 5, 6], 2 input channels a group.
  const at::Tensor input = at::randn({2, 4, 10, 12}).requires_grad_(true);
  const at::Tensor weight = at::randn({6, 2, 3, 3}).requires_grad_(true);
  const double forward = 2.0 * (2 * 6 * 5 * 6) * (2 * 3 * 3);
  const ConvolutionFlopCounter counter;
  const at::Tensor out = at::conv2d(input, weight, {}, 2, 1, 1, 2);
  ASSERT_EQ(out.sizes(), at::IntArrayRef({2, 6, 5, 6}));
  EXPECT_DOUBLE_EQ(counter.forward_flops(), forward);
  EXPECT_DOUBLE_EQ(counter.backward_flops(), 0.0);
  out.sum().backward();
  EXPECT_DOUBLE_EQ(counter.backward_flops(), 2 * forward);  // gradients of the input and of the weight
}

TEST(ConvolutionFlopCounter, ABackwardWithoutTheInputGradientCountsTheWeightGradientOnly) {
  const at::Tensor input = at::randn({1, 3, 8, 8});
  const at::Tensor weight = at::randn({5, 3, 1, 1}).requires_grad_(true);
  const ConvolutionFlopCounter counter;
  at::conv2d(input, weight).sum().backward();
  const double forward = 2.0 * (5 * 8 * 8) * 3;
  EXPECT_DOUBLE_EQ(counter.forward_flops(), forward);
  EXPECT_DOUBLE_EQ(counter.backward_flops(), forward);
}

TEST(ConvolutionFlopCounter, CountsOnlyWhileAliveAndOneAtATime) {
  const at::Tensor input = at::randn({1, 1, 4, 4}), weight = at::randn({1, 1, 3, 3});
  {
    const ConvolutionFlopCounter counter;
    EXPECT_THROW(ConvolutionFlopCounter(), std::exception);
  }
  at::conv2d(input, weight);  // unobserved
  const ConvolutionFlopCounter counter;
  EXPECT_DOUBLE_EQ(counter.forward_flops(), 0.0);
}

TEST(MeasuredConvolutionGflops, IsAPositiveFiniteRate) {
  const double gflops = measured_convolution_gflops(c10::Device(c10::kCPU), 1);
  EXPECT_GT(gflops, 0.0);
  EXPECT_TRUE(std::isfinite(gflops));
}

}  // namespace
}  // namespace fslam::net
