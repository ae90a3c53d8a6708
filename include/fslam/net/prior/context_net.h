// FoundationStereo's ContextNet (`ContextNetDino`, core/extractor.py) for the ViT-S variant.
//
// conv 7×7 (64) → BatchNorm → ReLU → residual layers 1–3 (64, 96 stride 2, 128 stride 2; 1/4 resolution) →
// concat the DPT feature map (32 channels at 1/4) → BasicConv 3×3 (BatchNorm, LeakyReLU) → per scale two heads
// (hidden, context): 1/4: residual block + conv; 1/8 (after layer4): residual block + conv; 1/16 (after layer5):
// conv. BatchNorm in eval mode with running statistics (eps 1e-5). Parameter names equal the official checkpoint's
// below `cnet.`; 4,768,800 parameters (+ 8,548 buffer elements), counting `norm3` and its alias `downsample.1`
// once. `down.*` and `norm.*` exist in the checkpoint but are not used by the forward pass.
#pragma once

#include <ATen/ATen.h>
#include <torch/nn/module.h>

#include <array>
#include <map>
#include <memory>
#include <string>

namespace fslam::net::prior {

struct ContextNetOutput {
  // Raw head outputs (before tanh / relu), index 0: 1/4, 1: 1/8, 2: 1/16 of the input; [B, 128, h, w] each.
  // Levels not computed (see ContextNet::forward's `levels`) are undefined tensors.
  std::array<at::Tensor, 3> hidden;   // outputsXX.0
  std::array<at::Tensor, 3> context;  // outputsXX.1
};

class ContextNet : public torch::nn::Module {
 public:
  ContextNet();
  // image_norm: [B, 3, H, W] (ImageNet-normalised, H, W multiples of 16); vit_feat: [B, 32, H/4, W/4] (FeatureNet's
  // DPT map). levels: 1 computes the 1/4 heads only, 3 all scales. taps: "cnet.layer3", "cnet.conv2", ...
  ContextNetOutput forward(const at::Tensor& image_norm, const at::Tensor& vit_feat, int levels = 3,
                           std::map<std::string, at::Tensor>* taps = nullptr) const;

 private:
  struct Layers;
  std::shared_ptr<Layers> layers_;
};

}  // namespace fslam::net::prior
