#include "fslam/net/prior/context_net.h"

#include "fslam/util/check.h"
#include "layers.h"

namespace fslam::net::prior {
namespace {
using namespace detail;
}  // namespace

struct ContextNet::Layers {
  std::shared_ptr<BatchNorm2d> norm1;
  std::shared_ptr<Conv2d> conv1;
  std::array<std::shared_ptr<ResidualBlock>, 10> layers;  // layer1..5, two blocks each
  std::shared_ptr<Conv2d> conv2_conv;
  std::shared_ptr<BatchNorm2d> conv2_bn;
  std::array<std::shared_ptr<ResidualBlock>, 2> res04, res08;
  std::array<std::shared_ptr<Conv2d>, 2> conv04, conv08, conv16;
};

ContextNet::ContextNet() : layers_(std::make_shared<Layers>()) {
  Layers& l = *layers_;
  l.norm1 = register_module("norm1", std::make_shared<BatchNorm2d>(64));
  l.conv1 = register_module("conv1", std::make_shared<Conv2d>(3, 64, 7, 1, 3));  // n_downsample = 2: stride 1
  const int64_t dims[5] = {64, 96, 128, 128, 128};
  const int64_t strides[5] = {1, 2, 2, 2, 2};
  int64_t in = 64;
  for (int i = 0; i < 5; ++i) {
    auto layer = register_module("layer" + std::to_string(i + 1), std::make_shared<Container>());
    l.layers[2 * i] = layer->add("0", std::make_shared<ResidualBlock>(in, dims[i], Norm::kBatch, strides[i]));
    l.layers[2 * i + 1] = layer->add("1", std::make_shared<ResidualBlock>(dims[i], dims[i], Norm::kBatch, 1));
    in = dims[i];
  }
  // Unused by the forward pass, kept for the checkpoint layout.
  auto down = register_module("down", std::make_shared<Container>());
  down->add("0", std::make_shared<Conv2d>(128, 128, 4, 4, 0));
  down->add("1", std::make_shared<BatchNorm2d>(128));
  auto conv2 = register_module("conv2", std::make_shared<Container>());
  l.conv2_conv = conv2->add("conv", std::make_shared<Conv2d>(128 + 32, 128, 3, 1, 1, false));
  l.conv2_bn = conv2->add("bn", std::make_shared<BatchNorm2d>(128));
  register_module("norm", std::make_shared<BatchNorm2d>(256));  // unused
  auto out04 = register_module("outputs04", std::make_shared<Container>());
  auto out08 = register_module("outputs08", std::make_shared<Container>());
  auto out16 = register_module("outputs16", std::make_shared<Container>());
  for (int k = 0; k < 2; ++k) {
    const std::string idx = std::to_string(k);
    auto s04 = out04->add(idx, std::make_shared<Container>());
    l.res04[k] = s04->add("0", std::make_shared<ResidualBlock>(128, 128, Norm::kBatch, 1));
    l.conv04[k] = s04->add("1", std::make_shared<Conv2d>(128, 128, 3, 1, 1));
    auto s08 = out08->add(idx, std::make_shared<Container>());
    l.res08[k] = s08->add("0", std::make_shared<ResidualBlock>(128, 128, Norm::kBatch, 1));
    l.conv08[k] = s08->add("1", std::make_shared<Conv2d>(128, 128, 3, 1, 1));
    l.conv16[k] = out16->add(idx, std::make_shared<Conv2d>(128, 128, 3, 1, 1));
  }
}

ContextNetOutput ContextNet::forward(const at::Tensor& image, const at::Tensor& vit_feat, int levels,
                                     std::map<std::string, at::Tensor>* taps) const {
  FSLAM_CHECK(image.dim() == 4 && image.size(1) == 3, "ContextNet: image must be [B, 3, H, W], got ", image.sizes());
  FSLAM_CHECK(image.size(2) % 16 == 0 && image.size(3) % 16 == 0,
              "ContextNet: image height and width must be "
              "multiples of 16, got ",
              image.size(2), "x", image.size(3));
  FSLAM_CHECK(vit_feat.dim() == 4 && vit_feat.size(0) == image.size(0) && vit_feat.size(1) == 32 &&
                  vit_feat.size(2) == image.size(2) / 4 && vit_feat.size(3) == image.size(3) / 4,
              "ContextNet: vit_feat must be [B, 32, H/4, W/4] for image ", image.sizes(), ", got ", vit_feat.sizes());
  FSLAM_CHECK(levels >= 1 && levels <= 3, "ContextNet: levels must be 1, 2 or 3, got ", levels);
  const Layers& l = *layers_;
  at::Tensor x = at::relu(l.norm1->forward(l.conv1->forward(image)));
  for (int i = 0; i < 6; ++i) x = l.layers[i]->forward(x);
  tap(taps, "cnet.layer3", x);
  x = leaky_relu_01(l.conv2_bn->forward(l.conv2_conv->forward(at::cat({x, vit_feat}, 1))));
  tap(taps, "cnet.conv2", x);
  ContextNetOutput out;
  for (int k = 0; k < 2; ++k) {
    at::Tensor o = l.conv04[k]->forward(l.res04[k]->forward(x));
    (k == 0 ? out.hidden : out.context)[0] = o;
    tap(taps, "cnet.outputs04." + std::to_string(k), o);
  }
  if (levels < 2) return out;
  at::Tensor y = l.layers[7]->forward(l.layers[6]->forward(x));
  tap(taps, "cnet.layer4", y);
  for (int k = 0; k < 2; ++k) {
    at::Tensor o = l.conv08[k]->forward(l.res08[k]->forward(y));
    (k == 0 ? out.hidden : out.context)[1] = o;
    tap(taps, "cnet.outputs08." + std::to_string(k), o);
  }
  if (levels < 3) return out;
  at::Tensor z = l.layers[9]->forward(l.layers[8]->forward(y));
  tap(taps, "cnet.layer5", z);
  for (int k = 0; k < 2; ++k) {
    at::Tensor o = l.conv16[k]->forward(z);
    (k == 0 ? out.hidden : out.context)[2] = o;
    tap(taps, "cnet.outputs16." + std::to_string(k), o);
  }
  return out;
}

}  // namespace fslam::net::prior
