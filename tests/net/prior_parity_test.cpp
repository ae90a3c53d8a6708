// Numerical parity of the prior branch with the official FoundationStereo code: the reference's intermediates
// and outputs at 192×256 under the deterministic weight rule (../shared/reference/parity/README.md).
#include <gtest/gtest.h>

#include <iostream>

#include "fslam/net/prior/prior_branch.h"
#include "prior_test_support.h"

namespace fslam {
namespace {

using net::prior::PriorBranch;

// max|ours − ref| / max|ref|, the README's measure.
double parity_error(const at::Tensor& ours, const at::Tensor& ref) {
  return (ours.to(at::kDouble) - ref.to(at::kDouble)).abs().max().item<double>() /
         ref.to(at::kDouble).abs().max().item<double>();
}

const std::vector<std::string>& comparison_order() {
  static const std::vector<std::string> order = {"image_norm",          "dino.input_resized", "dino.pos_embed_interp",
                                                 "dino.patch_embed",    "dino.tokens_in",     "dino.layer2_prenorm",
                                                 "dino.layer2_tokens",  "dino.layer2_cls",    "dino.layer5_prenorm",
                                                 "dino.layer5_tokens",  "dino.layer5_cls",    "dino.layer8_prenorm",
                                                 "dino.layer8_tokens",  "dino.layer8_cls",    "dino.layer11_prenorm",
                                                 "dino.layer11_tokens", "dino.layer11_cls",   "dpt.projects0",
                                                 "dpt.resize_layers0",  "dpt.projects1",      "dpt.resize_layers1",
                                                 "dpt.projects2",       "dpt.resize_layers2", "dpt.projects3",
                                                 "dpt.resize_layers3",  "dpt.path_4",         "dpt.path_3",
                                                 "dpt.path_2",          "dpt.path_1",         "dpt.output_conv1",
                                                 "edgenext.stem",       "edgenext.stage0",    "edgenext.stage1",
                                                 "edgenext.stage2",     "feature.x32",        "feature.x16",
                                                 "feature.x8",          "feature.deconv8_4",  "feature.vit_feat",
                                                 "feature.x4",          "cnet.layer3",        "cnet.conv2",
                                                 "cnet.outputs04.0",    "cnet.outputs04.1",   "cnet.layer4",
                                                 "cnet.outputs08.0",    "cnet.outputs08.1",   "cnet.layer5",
                                                 "cnet.outputs16.0",    "cnet.outputs16.1"};
  return order;
}

// Runs the branch (weights by the rule, in `dtype`) on the golden input and compares every intermediate in the
// order of the computation, so that the first failure localises a mismatch. The README's tolerances: 1e-4 of the
// tensor's maximum in general; 2e-3 for the decoder outputs x16/x8/x4, which are poorly conditioned under these
// weights (float32 vs float64 runs of the reference itself differ by up to 4e-4 there). deconv8_4 is the decoder
// stage between x8 and x4 (x4 = conv4(cat(deconv8_4, vit_feat))) and gets their tolerance.
void check_parity(at::ScalarType dtype, net::prior::TensorTaps* taps_out = nullptr) {
  FSLAM_SKIP_WITHOUT_PRIOR_REFERENCE();
  const auto golden = testing::load_tensor_dict(testing::prior_reference_dir() / "parity" / "golden_vits_192x256.pt");
  ASSERT_TRUE(golden.count("image_raw"));
  PriorBranch branch;
  branch.to(dtype);
  testing::fill_by_weight_rule(branch);
  net::prior::TensorTaps taps;
  const auto out = branch.features(golden.at("image_raw").to(dtype), &taps);
  for (const auto& name : comparison_order()) {
    ASSERT_TRUE(golden.count(name)) << "golden lacks " << name;
    ASSERT_TRUE(taps.count(name)) << "not recorded: " << name;
    const at::Tensor& ours = taps.at(name);
    const at::Tensor& ref = golden.at(name);
    ASSERT_EQ(ours.sizes(), ref.sizes()) << name;
    ASSERT_EQ(ours.scalar_type(), dtype) << name;
    const bool decoder =
        name == "feature.x4" || name == "feature.x8" || name == "feature.x16" || name == "feature.deconv8_4";
    const double tol = decoder ? 2e-3 : 1e-4;
    const double err = parity_error(ours, ref);
    std::cout << "parity[" << at::toString(dtype) << "] " << name << " " << err << "\n";
    ASSERT_LT(err, tol) << name << " (max|ref| = " << ref.abs().max().item<double>() << ")";
  }
  // The returned structure holds the same tensors as the taps.
  EXPECT_TRUE(out.feature.x4.equal(taps.at("feature.x4")));
  EXPECT_TRUE(out.cnet.context[0].equal(taps.at("cnet.outputs04.1")));
  if (taps_out != nullptr) *taps_out = std::move(taps);
}

TEST(PriorParity, Float32MatchesTheReferenceAt192x256) {
  check_parity(at::kFloat);
}

// `fslam prior-features --double`: the same port in float64 also matches the (float32) reference.
TEST(PriorParity, Float64MatchesTheReferenceAt192x256) {
  check_parity(at::kDouble);
}

}  // namespace
}  // namespace fslam
