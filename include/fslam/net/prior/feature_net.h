// FoundationStereo's FeatureNet (ViT-S variant): the geometric prior of the Hybrid Flow Network.
//
// A frozen DINOv2 ViT-S/14 (Depth-Anything-V2 weights) with its DPT head up to `output_conv1`, an EdgeNeXt-small
// CNN (stem + 4 stages), FoundationStereo's deconvolution decoder (deconv32_16, deconv16_8, deconv8_4) and `conv4`.
// Parameter names equal the official checkpoint's below `feature.` (e.g. `dino.depth_anything.pretrained.blocks.0.
// attn.qkv.weight`, `stages.2.blocks.8.xca.temperature`, `conv4.1.conv1.bias`); 34,893,961 parameters.
//
// Numerics (core/extractor.py Feature.forward): the ViT sees the input resized bicubically (align_corners = false)
// up to multiples of 112 (lcm of patch 14 and stride 16, at most 1344), its position embedding interpolated with
// DINOv2's +0.1 scale-factor rule; the DPT map is resized bilinearly (align_corners = true) to 14× the patch grid,
// then again to 1/4 of the input and concatenated to the decoder's 1/4 features before conv4.
#pragma once

#include <ATen/ATen.h>
#include <torch/nn/module.h>

#include <map>
#include <memory>
#include <string>

namespace fslam::net::prior {

// Intermediate tensors by name (the parity goldens' names: "dino.tokens_in", "dpt.path_1", "edgenext.stage0", ...).
using TensorTaps = std::map<std::string, at::Tensor>;

struct FeatureNetOutput {
  at::Tensor x4;        // [B, 128, H/4, W/4]  (96 decoder channels + 32 ViT channels, after conv4)
  at::Tensor x8;        // [B, 192, H/8, W/8]
  at::Tensor x16;       // [B, 320, H/16, W/16]
  at::Tensor x32;       // [B, 304, H/32, W/32]
  at::Tensor vit_feat;  // [B, 32, H/4, W/4]    the DPT feature map at 1/4 resolution
};

class FeatureNet : public torch::nn::Module {
 public:
  FeatureNet();
  // image_norm: [B, 3, H, W] float32/float64, RGB normalised with ImageNet mean/std; H, W multiples of 32.
  // taps: when given, receives the intermediate tensors under the goldens' names.
  FeatureNetOutput forward(const at::Tensor& image_norm, TensorTaps* taps = nullptr) const;

  // The ViT input size for an H×W image: each side rounded up to a multiple of 112 (aspect kept above 1344).
  static std::pair<int64_t, int64_t> vit_input_size(int64_t H, int64_t W);

 private:
  struct Layers;
  std::shared_ptr<Layers> layers_;
};

}  // namespace fslam::net::prior
