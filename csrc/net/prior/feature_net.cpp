#include "fslam/net/prior/feature_net.h"

#include <cmath>

#include "dinov2.h"
#include "edgenext.h"
#include "fslam/util/check.h"
#include "layers.h"

namespace fslam::net::prior {
namespace {

using namespace detail;

// FoundationStereo's ResnetBasicBlock with InstanceNorm and bias-free convolutions (identity skip):
// ReLU(x + IN(conv2(ReLU(IN(conv1 x))))).
struct InstanceBasicBlock : torch::nn::Module {
  explicit InstanceBasicBlock(int64_t channels) {
    conv1 = register_module("conv1", std::make_shared<Conv2d>(channels, channels, 3, 1, 1, false));
    conv2 = register_module("conv2", std::make_shared<Conv2d>(channels, channels, 3, 1, 1, false));
  }
  at::Tensor forward(const at::Tensor& x) const {
    at::Tensor y = at::relu(instance_norm2d(conv1->forward(x)));
    y = instance_norm2d(conv2->forward(y));
    return at::relu(y + x);
  }
  std::shared_ptr<Conv2d> conv1, conv2;
};

// Conv2x_IN(deconv = true, concat = true): LeakyReLU(IN(convT 4×4 stride 2)), resized to the skip's size when they
// differ, concatenated with the skip, then an InstanceBasicBlock over 2·out channels.
struct Deconv2x : torch::nn::Module {
  Deconv2x(int64_t in, int64_t out) {
    auto c1 = register_module("conv1", std::make_shared<Container>());
    deconv = c1->add("conv", std::make_shared<ConvTranspose2d>(in, out, 4, 2, 1, false));
    block = register_module("conv2", std::make_shared<InstanceBasicBlock>(2 * out));
  }
  at::Tensor forward(const at::Tensor& x, const at::Tensor& rem) const {
    at::Tensor y = leaky_relu_01(instance_norm2d(deconv->forward(x)));
    if (y.sizes() != rem.sizes()) y = resize_bilinear(y, rem.size(2), rem.size(3), /*align_corners=*/false);
    return block->forward(at::cat({y, rem}, 1));
  }
  std::shared_ptr<ConvTranspose2d> deconv;
  std::shared_ptr<InstanceBasicBlock> block;
};

}  // namespace

struct FeatureNet::Layers {
  std::shared_ptr<Conv2d> stem_conv;
  std::shared_ptr<LayerNorm2d> stem_norm;
  std::vector<std::shared_ptr<EdgeNextStage>> stages;
  std::shared_ptr<DepthAnythingFeature> dino;
  std::shared_ptr<Deconv2x> deconv32_16, deconv16_8, deconv8_4;
  std::shared_ptr<Conv2d> conv4_conv;
  std::shared_ptr<ResidualBlock> conv4_res1, conv4_res2;
};

FeatureNet::FeatureNet() : layers_(std::make_shared<Layers>()) {
  Layers& l = *layers_;
  const int64_t* dims = kEdgeNextDims;
  // Registration order follows the checkpoint: stem, stages, dino, decoder, conv4.
  auto stem = register_module("stem", std::make_shared<Container>());
  l.stem_conv = stem->add("0", std::make_shared<Conv2d>(3, dims[0], 4, 4, 0));
  l.stem_norm = stem->add("1", std::make_shared<LayerNorm2d>(dims[0]));
  auto stages = register_module("stages", std::make_shared<Container>());
  for (int i = 0; i < 4; ++i) l.stages.push_back(stages->add(std::to_string(i), std::make_shared<EdgeNextStage>(i)));
  l.dino = register_module("dino", std::make_shared<DepthAnythingFeature>());
  const int64_t vit_dim = 32;
  l.deconv32_16 = register_module("deconv32_16", std::make_shared<Deconv2x>(dims[3], dims[2]));
  l.deconv16_8 = register_module("deconv16_8", std::make_shared<Deconv2x>(2 * dims[2], dims[1]));
  l.deconv8_4 = register_module("deconv8_4", std::make_shared<Deconv2x>(2 * dims[1], dims[0]));
  const int64_t c4 = 2 * dims[0] + vit_dim;
  auto conv4 = register_module("conv4", std::make_shared<Container>());
  auto basic = conv4->add("0", std::make_shared<Container>());
  l.conv4_conv = basic->add("conv", std::make_shared<Conv2d>(c4, c4, 3, 1, 1, false));
  l.conv4_res1 = conv4->add("1", std::make_shared<ResidualBlock>(c4, c4, Norm::kInstance));
  l.conv4_res2 = conv4->add("2", std::make_shared<ResidualBlock>(c4, c4, Norm::kInstance));
}

std::pair<int64_t, int64_t> FeatureNet::vit_input_size(int64_t H, int64_t W) {
  // Utils.get_resize_keep_aspect_ratio(H, W, divider = 112, max_H = max_W = 1344).
  const double divider = 112, max_side = 1344;
  auto round_up = [&](double x) { return static_cast<int64_t>(std::ceil(x / divider) * divider); };
  int64_t h = round_up(static_cast<double>(H)), w = round_up(static_cast<double>(W));
  if (h > max_side || w > max_side) {
    if (h > w) {
      w = round_up(static_cast<double>(w) * max_side / static_cast<double>(h));
      h = static_cast<int64_t>(max_side);
    } else {
      h = round_up(static_cast<double>(h) * max_side / static_cast<double>(w));
      w = static_cast<int64_t>(max_side);
    }
  }
  return {h, w};
}

FeatureNetOutput FeatureNet::forward(const at::Tensor& image, TensorTaps* taps) const {
  FSLAM_CHECK(image.dim() == 4 && image.size(1) == 3, "FeatureNet: image must be [B, 3, H, W], got ", image.sizes());
  FSLAM_CHECK(image.size(2) % 32 == 0 && image.size(3) % 32 == 0 && image.size(2) > 0 && image.size(3) > 0,
              "FeatureNet: image height and width must be positive multiples of 32, got ", image.size(2), "x",
              image.size(3));
  FSLAM_CHECK(image.scalar_type() == layers_->stem_conv->weight.scalar_type(), "FeatureNet: image dtype ",
              image.scalar_type(), " differs from the weights' ", layers_->stem_conv->weight.scalar_type());
  const Layers& l = *layers_;
  const int64_t H = image.size(2), W = image.size(3);
  const auto [vh, vw] = vit_input_size(H, W);
  at::Tensor vit_in = at::upsample_bicubic2d(image, {vh, vw}, /*align_corners=*/false);
  tap(taps, "dino.input_resized", vit_in);
  at::Tensor vit_feat = l.dino->forward(vit_in, taps);
  vit_feat = resize_bilinear(vit_feat, H / 4, W / 4, /*align_corners=*/true);

  at::Tensor x = l.stem_norm->forward(l.stem_conv->forward(image));
  tap(taps, "edgenext.stem", x);
  at::Tensor x4 = l.stages[0]->forward(x);
  tap(taps, "edgenext.stage0", x4);
  at::Tensor x8 = l.stages[1]->forward(x4);
  tap(taps, "edgenext.stage1", x8);
  at::Tensor x16 = l.stages[2]->forward(x8);
  tap(taps, "edgenext.stage2", x16);
  at::Tensor x32 = l.stages[3]->forward(x16);

  FeatureNetOutput out;
  out.x32 = x32;
  out.x16 = l.deconv32_16->forward(x32, x16);
  out.x8 = l.deconv16_8->forward(out.x16, x8);
  at::Tensor d4 = l.deconv8_4->forward(out.x8, x4);
  tap(taps, "feature.deconv8_4", d4);
  at::Tensor y = at::cat({d4, vit_feat}, 1);
  y = leaky_relu_01(instance_norm2d(l.conv4_conv->forward(y)));
  out.x4 = l.conv4_res2->forward(l.conv4_res1->forward(y));
  out.vit_feat = vit_feat;
  tap(taps, "feature.x4", out.x4);
  tap(taps, "feature.x8", out.x8);
  tap(taps, "feature.x16", out.x16);
  tap(taps, "feature.x32", out.x32);
  tap(taps, "feature.vit_feat", out.vit_feat);
  return out;
}

}  // namespace fslam::net::prior
