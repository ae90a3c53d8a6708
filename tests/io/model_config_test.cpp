#include "fslam/io/model_config.h"

#include <gtest/gtest.h>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::io {
namespace {

using testing::error_of;

TEST(ModelConfig, DefaultsAreTheNetworkDefaults) {
  const net::HybridFlowNetOptions parsed = model_options_from_yaml("", "empty");
  EXPECT_EQ(model_config_yaml(parsed), model_config_yaml(net::HybridFlowNetOptions{}));
  Config config(model_config_defaults(), "defaults");
  EXPECT_EQ(model_config_yaml(model_options_from_config(config)), model_config_yaml(parsed));
}

TEST(ModelConfig, EveryOptionSurvivesTheYamlRoundTrip) {
  net::HybridFlowNetOptions o;
  o.prior = net::PriorKind::kFoundationStereo;
  o.corr.radius = 2;
  o.corr.levels = 3;
  o.corr.scale = corr::CorrScale::kInvSqrtDim;
  o.motion_clamp = 32;
  o.fusion_blocks = 1;
  o.reliability.tau_edge = 4.25;
  o.reliability.tau_node = 0.1 + 0.2;  // not exactly representable in short decimal
  o.ba.steps = 3;
  o.ba.ep = 0.01;
  o.ba.lm = 1e-5;
  o.ba.eta_factor = 0.2;
  o.ba.use_geometry = false;
  o.ba.geometry_tau = 1.5;
  o.ba.weight_scale = 2e-3;
  o.ba.min_disp = 1e-4;
  o.ba.fixed_poses = 1;
  o.ba.implementation = ba::Implementation::kFused;
  const std::string yaml = model_config_yaml(o);
  const net::HybridFlowNetOptions back = model_options_from_yaml(yaml, "round trip");
  EXPECT_EQ(back.prior, o.prior);
  EXPECT_EQ(back.corr.radius, 2);
  EXPECT_EQ(back.corr.levels, 3);
  EXPECT_EQ(back.corr.scale, corr::CorrScale::kInvSqrtDim);
  EXPECT_EQ(back.motion_clamp, 32.0);
  EXPECT_EQ(back.fusion_blocks, 1);
  EXPECT_EQ(back.reliability.tau_edge, 4.25);
  EXPECT_EQ(back.reliability.tau_node, 0.1 + 0.2);
  EXPECT_EQ(back.ba.steps, 3);
  EXPECT_EQ(back.ba.ep, 0.01);
  EXPECT_EQ(back.ba.lm, 1e-5);
  EXPECT_EQ(back.ba.eta_factor, 0.2);
  EXPECT_FALSE(back.ba.use_geometry);
  EXPECT_EQ(back.ba.geometry_tau, 1.5);
  EXPECT_EQ(back.ba.weight_scale, 2e-3);
  EXPECT_EQ(back.ba.min_disp, 1e-4);
  EXPECT_EQ(back.ba.fixed_poses, 1);
  EXPECT_EQ(back.ba.implementation, ba::Implementation::kFused);
  EXPECT_EQ(model_config_yaml(back), yaml);
}

TEST(ModelConfig, OtherSectionsAreIgnoredAndMissingKeysDefault) {
  const auto o = model_options_from_yaml("train:\n  steps: 3\nmodel:\n  ba_steps: 4\ndata:\n  frames: 6\n", "ckpt");
  EXPECT_EQ(o.ba.steps, 4);
  EXPECT_EQ(o.corr.radius, 3);
}

// Checkpoints and exported models written when the keys were flat (`ba_steps`) load with the values they hold.
TEST(ModelConfig, FlatKeysOfEarlierVersionsReadAsTheirFieldPaths) {
  const auto o = model_options_from_yaml(
      "model:\n  prior: foundationstereo\n  corr_radius: 2\n  corr_scale: inv_sqrt_dim\n  tau_node: 4.0\n"
      "  ba_steps: 5\n  geometry: false\n  fixed_poses: 1\n  ba_implementation: fused\n",
      "old checkpoint");
  EXPECT_EQ(o.prior, net::PriorKind::kFoundationStereo);
  EXPECT_EQ(o.corr.radius, 2);
  EXPECT_EQ(o.corr.scale, corr::CorrScale::kInvSqrtDim);
  EXPECT_EQ(o.reliability.tau_node, 4.0);
  EXPECT_EQ(o.ba.steps, 5);
  EXPECT_FALSE(o.ba.use_geometry);
  EXPECT_EQ(o.ba.fixed_poses, 1);
  EXPECT_EQ(o.ba.implementation, ba::Implementation::kFused);
  EXPECT_EQ(model_config_yaml(o), model_config_yaml(model_options_from_yaml(model_config_yaml(o), "current")));
  // In a config a user writes, a flat key is an error that names its field path.
  Config config(model_config_defaults(), "defaults", model_renamed_keys());
  EXPECT_NE(error_of([&] { config.apply_override("model.ba_steps=3"); }).find("is now model.ba.steps"),
            std::string::npos);
}

TEST(ModelConfig, BadKeysAndValuesNameTheKey) {
  EXPECT_NE(error_of([] { model_options_from_yaml("model:\n  bogus: 1\n", "my.yaml"); }).find("model.bogus"),
            std::string::npos);
  EXPECT_NE(error_of([] { model_options_from_yaml("model:\n  bogus: 1\n", "my.yaml"); }).find("my.yaml"),
            std::string::npos);
  EXPECT_NE(
      error_of([] { model_options_from_yaml("model:\n  corr:\n    radius: wide\n", "x"); }).find("model.corr.radius"),
      std::string::npos);
  EXPECT_NE(error_of([] { model_options_from_yaml("model:\n  prior: midas\n", "x"); }).find("model.prior"),
            std::string::npos);
  EXPECT_NE(error_of([] { model_options_from_yaml("model:\n  corr_scale: big\n", "x"); }).find("model.corr.scale"),
            std::string::npos);
  EXPECT_NE(error_of([] { model_options_from_yaml("model:\n  ba_steps: 0\n", "x"); }).find("steps"), std::string::npos);
  EXPECT_NE(error_of([] { model_options_from_yaml("model: [1\n", "broken.yaml"); }).find("broken.yaml"),
            std::string::npos);
  // A model.fslam's config builds the network before its weights are read: sizes beyond any network are errors.
  const std::string radius = error_of([] { model_options_from_yaml("model:\n  corr_radius: 100000\n", "x"); });
  EXPECT_NE(radius.find("model.corr.radius must be in [0, 16], got 100000"), std::string::npos) << radius;
  const std::string blocks = error_of([] { model_options_from_yaml("model:\n  fusion_blocks: 100000\n", "x"); });
  EXPECT_NE(blocks.find("model.fusion_blocks must be in [0, 64], got 100000"), std::string::npos) << blocks;
}

}  // namespace
}  // namespace fslam::io
