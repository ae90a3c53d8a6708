// PriorBranch::set_inference_dtype: float16 / bfloat16 inference under CUDA autocast against the float32 run of
// the same weights (CUDA only, skipped visibly without a device), and its rejection on CPU.
#include <gtest/gtest.h>
#include <torch/cuda.h>

#include <iostream>

#include "fslam/net/prior/prior_branch.h"
#include "fslam/util/check.h"
#include "prior_test_support.h"
#include "test_support.h"

namespace fslam {
namespace {

using net::prior::PriorBranch;

// A smooth RGB image in 0..255 (not rounded), [1, 3, H, W] float32.
at::Tensor smooth_image(int64_t H, int64_t W) {
  at::Tensor y = at::arange(H, at::kFloat).view({1, 1, H, 1});
  at::Tensor x = at::arange(W, at::kFloat).view({1, 1, 1, W});
  at::Tensor c = at::arange(3, at::kFloat).view({1, 3, 1, 1});
  return 127.5 + 127.5 * at::sin(0.05 * x + 0.07 * y + 1.3 * c) * at::cos(0.03 * x - 0.02 * y);
}

TEST(PriorBranchInference, ReducedPrecisionOnCpuIsRejected) {
  PriorBranch branch;
  EXPECT_EQ(branch.inference_dtype(), at::kFloat);
  branch.set_inference_dtype(at::kHalf);
  const at::Tensor image = smooth_image(64, 64);
  try {
    branch.forward(image);
    FAIL() << "float16 inference on CPU weights did not throw";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("CUDA"), std::string::npos) << error.what();
  }
  branch.set_inference_dtype(at::kBFloat16);
  EXPECT_THROW(branch.features(image), Error);
  EXPECT_THROW(branch.set_inference_dtype(at::kDouble), Error);
  // Back to float32, the CPU run works.
  branch.set_inference_dtype(at::kFloat);
  EXPECT_EQ(branch.forward(image).features.scalar_type(), at::kFloat);
}

// At the SLAM size (384×512 working resolution, prior at 192×256), on well-conditioned random weights (the weight
// rule's ContextNet activations of 1e9 would overflow float16). Tolerances, relative to max|float32 output|: 2e-2
// for float16 (10-bit mantissa) and 8e-2 for bfloat16 (7-bit mantissa) — several times the rounding of a
// single product, as errors accumulate over ~60 layers; a wrong cast or a saturated activation gives O(1).
TEST(PriorCuda, Float16AndBFloat16InferenceMatchFloat32) {
  FSLAM_REQUIRE_CUDA();
  PriorBranch branch;
  testing::fill_well_conditioned(branch, 7);
  branch.to(at::Device(at::kCUDA, 0));
  const at::Tensor image = smooth_image(384, 512).to(at::kCUDA);
  const at::Tensor image_half = at::avg_pool2d(image, {2, 2}, {2, 2});
  const auto reference = branch.forward(image);
  const auto reference_all = branch.features(image_half);
  ASSERT_GT(reference.features.abs().max().item<double>(), 0.0);
  for (const auto& [dtype, tolerance] : {std::pair{at::kHalf, 2e-2}, std::pair{at::kBFloat16, 8e-2}}) {
    branch.set_inference_dtype(dtype);
    const auto out = branch.forward(image);
    const auto all = branch.features(image_half);
    branch.set_inference_dtype(at::kFloat);
    const std::vector<std::pair<std::string, std::pair<at::Tensor, at::Tensor>>> pairs = {
        {"features", {out.features, reference.features}},
        {"hidden", {out.hidden, reference.hidden}},
        {"context", {out.context, reference.context}},
        {"feature.x4", {all.feature.x4, reference_all.feature.x4}},
        {"feature.x8", {all.feature.x8, reference_all.feature.x8}},
        {"feature.x16", {all.feature.x16, reference_all.feature.x16}},
        {"feature.x32", {all.feature.x32, reference_all.feature.x32}},
        {"feature.vit_feat", {all.feature.vit_feat, reference_all.feature.vit_feat}},
        {"cnet.hidden16", {all.cnet.hidden[2], reference_all.cnet.hidden[2]}},
        {"cnet.context16", {all.cnet.context[2], reference_all.cnet.context[2]}}};
    for (const auto& [name, tensors] : pairs) {
      const auto& [ours, ref] = tensors;
      ASSERT_EQ(ours.scalar_type(), at::kFloat) << name;
      ASSERT_EQ(ours.sizes(), ref.sizes()) << name;
      ASSERT_TRUE(at::isfinite(ours).all().item<bool>()) << name;
      const double error = testing::relative_error(ours, ref);  // max|ours − ref| / max|ref|
      std::cout << c10::toString(dtype) << " " << name << " " << error << "\n";
      EXPECT_LT(error, tolerance) << c10::toString(dtype) << " " << name;
      // Not the float32 run again: the reduced type did change the numbers.
      EXPECT_GT(error, 0.0) << c10::toString(dtype) << " " << name;
    }
  }
}

}  // namespace
}  // namespace fslam
