// Tests of the trainable parts of the Hybrid Flow Network: encoders, fusion, update operator, convex up-sampling,
// gradient gate.
#include "fslam/net/update_operator.h"

#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include "fslam/net/convex_upsample.h"
#include "fslam/net/descriptor_fusion.h"
#include "fslam/net/gradient_gate.h"
#include "fslam/net/residual_encoder.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::net {
namespace {

TEST(GradientGate, ForwardIsIdentityAndBackwardDropsLargeAndNanEntries) {
  const at::Tensor x = at::randn({5}, at::kDouble).set_requires_grad(true);
  const at::Tensor y = gradient_gate(x);
  EXPECT_TRUE(at::equal(y, x));
  const at::Tensor upstream = at::tensor({0.005, -0.009, 0.02, NAN, -0.5}, at::kDouble);
  y.backward(upstream);
  const at::Tensor expected = at::tensor({0.005, -0.009, 0.0, 0.0, 0.0}, at::kDouble);
  EXPECT_TRUE(at::equal(x.grad(), expected)) << x.grad();
}

TEST(ResidualEncoder, MapsImagesToTheEighthGrid) {
  ResidualEncoder adaptation(128, EncoderNorm::kInstance);
  ResidualEncoder context(256, EncoderNorm::kNone);
  const at::Tensor images = at::randn({1, 2, 3, 64, 96});
  EXPECT_EQ(adaptation->forward(images).sizes(), (at::IntArrayRef{1, 2, 128, 8, 12}));
  EXPECT_EQ(context->forward(images).sizes(), (at::IntArrayRef{1, 2, 256, 8, 12}));
  EXPECT_THROW(adaptation->forward(at::randn({1, 2, 3, 60, 96})), fslam::Error);
  EXPECT_THROW(adaptation->forward(at::randn({2, 3, 64, 96})), fslam::Error);
}

TEST(ResidualEncoder, InstanceNormMakesItInvariantToContrast) {
  ResidualEncoder encoder(128, EncoderNorm::kInstance);
  const at::Tensor images = at::randn({1, 1, 3, 32, 32});
  // A positive scale of the input is absorbed by the first instance norm: conv1 is linear and its bias is removed
  // by the mean subtraction.
  const at::Tensor a = encoder->forward(images);
  const at::Tensor b = encoder->forward(3.0 * images);
  EXPECT_LT(fslam::testing::relative_error(b, a), 1e-3);
}

TEST(DescriptorFusion, ShapesAndBadInput) {
  DescriptorFusion fusion(128, 128, 128, 2);
  const at::Tensor prior = at::randn({2, 128, 6, 8}), adaptation = at::randn({2, 128, 6, 8});
  const at::Tensor descriptor = fusion->forward(prior, adaptation);
  EXPECT_EQ(descriptor.sizes(), (at::IntArrayRef{2, 128, 6, 8}));
  // Signed output: the 1×1 projection follows the last ReLU.
  EXPECT_LT(descriptor.min().item<double>(), 0.0);
  EXPECT_THROW(fusion->forward(prior, at::randn({2, 64, 6, 8})), fslam::Error);
}

// Independent reference of convex up-sampling: explicit loops over full-resolution pixels.
TEST(ConvexUpsample, MatchesPerPixelConvexCombination) {
  at::manual_seed(3);
  const int64_t h = 3, w = 4, c = 2;
  const at::Tensor data = at::randn({1, c, h, w}, at::kDouble);
  const at::Tensor mask = at::randn({1, 576, h, w}, at::kDouble);
  const at::Tensor up = convex_upsample(data, mask);
  ASSERT_EQ(up.sizes(), (at::IntArrayRef{1, c, 8 * h, 8 * w}));
  const at::Tensor logits = mask.view({9, 8, 8, h, w});
  for (int64_t y = 0; y < h; ++y) {
    for (int64_t x = 0; x < w; ++x) {
      for (int64_t a = 0; a < 8; ++a) {
        for (int64_t b = 0; b < 8; ++b) {
          const at::Tensor weights = at::softmax(logits.index({at::indexing::Slice(), a, b, y, x}), 0);
          for (int64_t ch = 0; ch < c; ++ch) {
            double expected = 0.0;
            for (int64_t k = 0; k < 9; ++k) {
              const int64_t yy = y + k / 3 - 1, xx = x + k % 3 - 1;
              if (yy < 0 || yy >= h || xx < 0 || xx >= w) continue;
              expected += weights[k].item<double>() * data[0][ch][yy][xx].item<double>();
            }
            EXPECT_NEAR(up[0][ch][8 * y + a][8 * x + b].item<double>(), expected, 1e-12);
          }
        }
      }
    }
  }
}

TEST(ConvexUpsample, ConstantFieldStaysConstantInTheInterior) {
  const at::Tensor disps = at::full({1, 2, 4, 5}, 0.7);
  const at::Tensor up = upsample_disparity(disps, at::randn({1, 2, 576, 4, 5}));
  EXPECT_EQ(up.sizes(), (at::IntArrayRef{1, 2, 32, 40}));
  // Away from the zero-padded border every combination of 0.7s is 0.7.
  const at::Tensor interior = up.narrow(2, 8, 16).narrow(3, 8, 24);
  EXPECT_LT((interior - 0.7).abs().max().item<double>(), 1e-6);
}

struct UpdateInputs {
  at::Tensor hidden, context, corr, motion, mask, ii;
};

UpdateInputs make_inputs(int64_t e, int64_t h, int64_t w, uint64_t seed) {
  at::manual_seed(seed);
  UpdateInputs in;
  in.hidden = at::tanh(at::randn({1, e, 128, h, w}));
  in.context = at::relu(at::randn({1, e, 128, h, w}));
  in.corr = at::randn({1, e, 196, h, w});
  in.motion = at::randn({1, e, 4, h, w});
  in.mask = at::ones({1, e, 1, h, w});
  in.ii = at::arange(e, at::kLong) % 3;
  return in;
}

TEST(UpdateOperator, OutputShapesAndRanges) {
  UpdateOperator update;
  const UpdateInputs in = make_inputs(5, 4, 6, 1);
  const UpdateOutput out = update->forward(in.hidden, in.context, in.corr, in.motion, in.mask, in.ii);
  EXPECT_EQ(out.hidden.sizes(), (at::IntArrayRef{1, 5, 128, 4, 6}));
  EXPECT_EQ(out.delta.sizes(), (at::IntArrayRef{1, 5, 4, 6, 2}));
  EXPECT_EQ(out.weight.sizes(), (at::IntArrayRef{1, 5, 4, 6, 2}));
  EXPECT_EQ(out.eta.sizes(), (at::IntArrayRef{1, 3, 4, 6}));
  EXPECT_EQ(out.upmask.sizes(), (at::IntArrayRef{1, 3, 576, 4, 6}));
  EXPECT_TRUE(at::equal(out.frames, at::tensor({0, 1, 2}, at::kLong)));
  EXPECT_GT(out.weight.min().item<double>(), 0.0);
  EXPECT_LT(out.weight.max().item<double>(), 1.0);
  EXPECT_GT(out.eta.min().item<double>(), 0.0);
}

TEST(UpdateOperator, ZeroMaskHidesTheCorrelationAndUnitMaskPassesIt) {
  UpdateOperator update;
  UpdateInputs in = make_inputs(3, 4, 6, 2);
  const at::Tensor zero_mask = at::zeros_like(in.mask);
  // M = 0: the correlation features reaching the aggregator are those of a zero volume, whatever the volume.
  const at::Tensor hidden_a = update->correlation_features(in.corr, zero_mask);
  const at::Tensor hidden_b = update->correlation_features(10 * at::randn_like(in.corr), zero_mask);
  EXPECT_TRUE(at::equal(hidden_a, hidden_b));
  EXPECT_TRUE(at::equal(hidden_a, update->correlation_features(at::zeros_like(in.corr), in.mask)));
  // M = 1: the volume passes unchanged.
  EXPECT_TRUE(at::equal(update->correlation_features(in.corr, in.mask),
                        update->correlation_features(in.corr * 1.0, at::ones_like(in.mask))));
  const UpdateOutput masked = update->forward(in.hidden, in.context, in.corr, in.motion, zero_mask, in.ii);
  const UpdateOutput masked_other =
      update->forward(in.hidden, in.context, 5 * in.corr + 1, in.motion, zero_mask, in.ii);
  EXPECT_TRUE(at::equal(masked.delta, masked_other.delta));
  const UpdateOutput open = update->forward(in.hidden, in.context, in.corr, in.motion, in.mask, in.ii);
  const UpdateOutput open_other = update->forward(in.hidden, in.context, 5 * in.corr + 1, in.motion, in.mask, in.ii);
  EXPECT_FALSE(at::equal(open.delta, open_other.delta));
}

TEST(UpdateOperator, FrameHeadsAverageTheEdgesOfEachSourceFrame) {
  const at::Tensor per_edge = at::randn({1, 4, 2, 3, 3});
  const at::Tensor ii = at::tensor({2, 0, 2, 2}, at::kLong);
  const auto [mean, frames] = mean_over_source_frames(per_edge, ii);
  EXPECT_TRUE(at::equal(frames, at::tensor({0, 2}, at::kLong)));
  EXPECT_TRUE(at::allclose(mean[0][0], per_edge[0][1]));
  EXPECT_TRUE(at::allclose(mean[0][1], (per_edge[0][0] + per_edge[0][2] + per_edge[0][3]) / 3));
}

TEST(UpdateOperator, InferenceInChunksOfEdgesEqualsOnePassOverAllOfThem) {
  // 70 edges: without autograd the per-edge layers run in chunks (32, 32, 6); with it in one pass. The frame heads
  // average edges of every chunk (ii cycles over 3 frames), so a chunk boundary that broke them would show there.
  UpdateOperator update;
  const UpdateInputs in = make_inputs(70, 4, 6, 5);
  at::Tensor one_pass_hidden, one_pass_delta, one_pass_weight, one_pass_eta, one_pass_upmask;
  {
    const at::AutoGradMode grad(true);
    const UpdateOutput out = update->forward(in.hidden, in.context, in.corr, in.motion, in.mask, in.ii);
    ASSERT_TRUE(out.hidden.requires_grad());
    one_pass_hidden = out.hidden.detach();
    one_pass_delta = out.delta.detach();
    one_pass_weight = out.weight.detach();
    one_pass_eta = out.eta.detach();
    one_pass_upmask = out.upmask.detach();
  }
  const at::NoGradGuard no_grad;
  const UpdateOutput chunked = update->forward(in.hidden, in.context, in.corr, in.motion, in.mask, in.ii);
  ASSERT_FALSE(chunked.hidden.requires_grad());
  // The same convolutions on fewer rows: equal up to the backend's batch-size-dependent summation order.
  const auto same = [](const at::Tensor& a, const at::Tensor& b) {
    return a.sizes() == b.sizes() && at::allclose(a, b, 1e-5, 1e-6);
  };
  EXPECT_TRUE(same(chunked.hidden, one_pass_hidden));
  EXPECT_TRUE(same(chunked.delta, one_pass_delta));
  EXPECT_TRUE(same(chunked.weight, one_pass_weight));
  EXPECT_TRUE(same(chunked.eta, one_pass_eta));
  EXPECT_TRUE(same(chunked.upmask, one_pass_upmask));
}

TEST(UpdateOperator, BackwardReachesEveryParameterWithoutNan) {
  UpdateOperator update;
  const UpdateInputs in = make_inputs(3, 4, 6, 4);
  const UpdateOutput out = update->forward(in.hidden, in.context, in.corr, in.motion, in.mask, in.ii);
  // Small loss: the gradient gate drops entries above 0.01.
  (1e-3 * (out.delta.sum() + out.weight.sum() + out.eta.sum() + out.upmask.sum() + out.hidden.sum())).backward();
  for (const auto& item : update->named_parameters()) {
    ASSERT_TRUE(item.value().grad().defined()) << item.key();
    EXPECT_TRUE(at::isfinite(item.value().grad()).all().item<bool>()) << item.key();
  }
}

TEST(UpdateOperator, RejectsMismatchedInputs) {
  UpdateOperator update;
  const UpdateInputs in = make_inputs(3, 4, 6, 5);
  EXPECT_THROW(update->forward(in.hidden, in.context, in.corr.narrow(2, 0, 100), in.motion, in.mask, in.ii),
               fslam::Error);
  EXPECT_THROW(update->forward(in.hidden, in.context, in.corr, in.motion, in.mask, in.ii.narrow(0, 0, 2)),
               fslam::Error);
  EXPECT_THROW(update->forward(in.hidden, in.context, in.corr, in.motion.narrow(4, 0, 3), in.mask, in.ii),
               fslam::Error);
}

}  // namespace
}  // namespace fslam::net
