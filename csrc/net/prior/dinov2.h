// DINOv2 ViT-S/14 (as fine-tuned by Depth-Anything-V2) and its DPT head up to `output_conv1` (private).
//
// Names follow the official checkpoint under `feature.dino.depth_anything.{pretrained,depth_head}`.
#pragma once

#include <vector>

#include "layers.h"

namespace fslam::net::prior::detail {

// One pre-norm transformer block: x += ls1·attn(norm1 x); x += ls2·mlp(norm2 x) (softmax attention, exact GELU).
struct VitBlock : torch::nn::Module {
  VitBlock(int64_t dim, int64_t heads);
  at::Tensor forward(const at::Tensor& x) const;
  int64_t heads;
  std::shared_ptr<LayerNorm> norm1, norm2;
  std::shared_ptr<Linear> qkv, proj, fc1, fc2;
  at::Tensor ls1_gamma, ls2_gamma;
};

// DINOv2 ViT-S/14: 384 channels, 12 blocks, 6 heads, a 37×37 position-embedding grid (pretraining at 518²).
struct VisionTransformer : torch::nn::Module {
  VisionTransformer();
  // The class token and patch tokens after blocks `layers` (each passed through the final norm):
  // image [B, 3, H, W] with H, W multiples of 14 → per layer {patch tokens [B, H/14·W/14, 384], cls [B, 384]}.
  std::vector<std::pair<at::Tensor, at::Tensor>> intermediate_layers(const at::Tensor& image,
                                                                     const std::vector<int64_t>& layers,
                                                                     Taps* taps) const;
  // DINOv2's interpolate_pos_encoding: bicubic with scale factors ((h+0.1)/37, (w+0.1)/37) → [1, 1+h·w, 384].
  at::Tensor interpolate_pos_encoding(int64_t patches_h, int64_t patches_w) const;

  static constexpr int64_t kDim = 384, kDepth = 12, kHeads = 6, kPatch = 14, kGrid = 37;
  at::Tensor cls_token, pos_embed, mask_token;
  std::shared_ptr<Conv2d> patch_proj;
  std::vector<std::shared_ptr<VitBlock>> blocks;
  std::shared_ptr<LayerNorm> norm;
};

// Depth-Anything's ResidualConvUnit: x + conv2(relu(conv1(relu(x)))).
struct ResidualConvUnit : torch::nn::Module {
  explicit ResidualConvUnit(int64_t features);
  at::Tensor forward(const at::Tensor& x) const;
  std::shared_ptr<Conv2d> conv1, conv2;
};

// Depth-Anything's FeatureFusionBlock (align_corners = true): [x0 + rcu1(x1)] → rcu2 → bilinear resize → 1×1 conv.
struct FeatureFusionBlock : torch::nn::Module {
  explicit FeatureFusionBlock(int64_t features);
  // out_h/out_w ≤ 0: scale factor 2.
  at::Tensor forward(const at::Tensor& x0, const at::Tensor* x1, int64_t out_h, int64_t out_w) const;
  std::shared_ptr<Conv2d> out_conv;
  std::shared_ptr<ResidualConvUnit> unit1, unit2;
};

// The DPT head of Depth-Anything-V2 (ViT-S: features 64, out_channels 48/96/192/384) up to output_conv1, whose
// result is resized bilinearly (align_corners = true) to 14× the patch grid. The depth tail output_conv2 is
// registered (checkpoint layout) but not evaluated.
struct DptHead : torch::nn::Module {
  DptHead();
  at::Tensor forward(const std::vector<std::pair<at::Tensor, at::Tensor>>& features, int64_t patches_h,
                     int64_t patches_w, Taps* taps) const;
  std::vector<std::shared_ptr<Conv2d>> projects;
  std::shared_ptr<ConvTranspose2d> resize0, resize1;
  std::shared_ptr<Conv2d> resize3;
  std::vector<std::shared_ptr<Conv2d>> layer_rn;
  std::vector<std::shared_ptr<FeatureFusionBlock>> refinenet;  // refinenet1..4
  std::shared_ptr<Conv2d> output_conv1;
};

// FoundationStereo's DepthAnythingFeature (`feature.dino`): ViT input → DPT `out` map (32 channels, 14× grid).
struct DepthAnythingFeature : torch::nn::Module {
  DepthAnythingFeature();
  // image [B, 3, H, W], H, W multiples of 14 → [B, 32, H, W].
  at::Tensor forward(const at::Tensor& image, Taps* taps) const;
  std::shared_ptr<VisionTransformer> vit;
  std::shared_ptr<DptHead> head;
};

}  // namespace fslam::net::prior::detail
