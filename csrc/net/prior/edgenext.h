// EdgeNeXt-small (timm `edgenext_small`) stem and stages, as FoundationStereo's FeatureNet uses them (private).
//
// Names follow the official checkpoint under `feature.stem` / `feature.stages`.
#pragma once

#include <vector>

#include "layers.h"

namespace fslam::net::prior::detail {

// Inverted-bottleneck conv block: x + γ·fc2(GELU(fc1(LN(dwconv_k(x))))) (channels-last MLP).
struct EdgeConvBlock : torch::nn::Module {
  EdgeConvBlock(int64_t dim, int64_t kernel);
  at::Tensor forward(const at::Tensor& x) const;
  at::Tensor gamma;
  std::shared_ptr<Conv2d> conv_dw;
  std::shared_ptr<LayerNorm> norm;
  std::shared_ptr<Linear> fc1, fc2;
};

// timm's PositionalEncodingFourier (hidden 32, temperature 1e4) followed by its 1×1 token projection.
struct PositionalEncodingFourier : torch::nn::Module {
  explicit PositionalEncodingFourier(int64_t dim);
  // → [B, dim, H, W]
  at::Tensor forward(int64_t B, int64_t H, int64_t W) const;
  static constexpr int64_t kHidden = 32;
  std::shared_ptr<Conv2d> token_projection;
};

// SplitTransposeBlock: multi-scale depthwise convs on channel splits, cross-covariance attention (XCA) over the
// channels with per-head temperature, then the inverted-bottleneck MLP.
struct SplitTransposeBlock : torch::nn::Module {
  SplitTransposeBlock(int64_t dim, int64_t scales, int64_t heads, bool pos_emb);
  at::Tensor forward(const at::Tensor& x) const;
  int64_t heads;
  at::Tensor gamma_xca, gamma, temperature;
  std::vector<std::shared_ptr<Conv2d>> convs;
  std::shared_ptr<PositionalEncodingFourier> pos_embd;
  std::shared_ptr<LayerNorm> norm_xca, norm;
  std::shared_ptr<Linear> qkv, proj, fc1, fc2;
};

// One stage: optional downsample (LayerNorm2d → conv 2×2 stride 2), then conv blocks, then one global block.
struct EdgeNextStage : torch::nn::Module {
  EdgeNextStage(int index);
  at::Tensor forward(const at::Tensor& x) const;
  std::shared_ptr<LayerNorm2d> down_norm;
  std::shared_ptr<Conv2d> down_conv;
  std::vector<std::shared_ptr<EdgeConvBlock>> conv_blocks;
  std::shared_ptr<SplitTransposeBlock> global_block;
};

// Channel widths of the four stages of EdgeNeXt-small.
inline constexpr int64_t kEdgeNextDims[4] = {48, 96, 160, 304};

}  // namespace fslam::net::prior::detail
