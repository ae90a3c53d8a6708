// The frozen prior branch of the Hybrid Flow Network (DESIGN.md §4 net/): FoundationStereo's FeatureNet and
// ContextNet run at half the working resolution, so that their 1/4-scale outputs land on the 1/8 SLAM grid.
//
// Frozen: every parameter and buffer has requires_grad = false, the module stays in eval mode (train() is a no-op),
// and forward runs under no-grad, so its outputs carry no autograd graph. Child modules are named `feature`,
// `cnet` (and `cam`, `sam` when enabled), so named_parameters() gives the official checkpoint's names.
#pragma once

#include <ATen/ATen.h>
#include <torch/nn/module.h>

#include <memory>

#include "fslam/net/prior/context_net.h"
#include "fslam/net/prior/feature_net.h"

namespace fslam::net::prior {

struct PriorBranchOptions {
  // Apply FoundationStereo's channel attention `cam` to the context (context ← cam(context)·context) and register
  // `cam.*` / `sam.*` (sam's spatial attention map is returned in PriorOutput::spatial_attention). Off by default:
  // the paper names only the ContextNet.
  bool attention = false;
};

struct PriorOutput {
  at::Tensor features;           // [B, 128, H/8, W/8] FeatureNet's 1/4 output of the half-resolution image
  at::Tensor hidden;             // [B, 128, H/8, W/8] tanh(ContextNet 1/4 hidden head)
  at::Tensor context;            // [B, 128, H/8, W/8] relu(ContextNet 1/4 context head) (× cam when enabled)
  at::Tensor spatial_attention;  // [B, 1, H/8, W/8] sigmoid map of `sam` when enabled, else undefined
};

// forward()'s first half: FeatureNet's output and what ContextNet needs of it (the SLAM driver runs ContextNet for
// keyframes only). norm and vit_feat cover the padded half-resolution image (see PriorBranch::forward).
struct PriorFeatureStage {
  at::Tensor features;                  // [B, 128, H/8, W/8] as PriorOutput::features (cropped back to the grid)
  at::Tensor vit_feat;                  // [B, 32, Hp/8, Wp/8] FeatureNet's DPT feature map (the inference dtype)
  at::Tensor norm;                      // [B, 3, Hp/2, Wp/2] the normalised, padded half-resolution image
  int64_t grid_top = 0, grid_left = 0;  // where the H/8 × W/8 grid starts in the padded 1/4-scale maps
};

// The replicate padding that brings the half-resolution image (h = H/2, w = W/2, multiples of 4) to multiples of
// 32, FoundationStereo's InputPadder(divis_by=32) rule, except that the top/left share is rounded down to a multiple
// of 4 so the 1/4-scale outputs crop back onto whole grid cells.
struct PriorPadding {
  int64_t top = 0, bottom = 0, left = 0, right = 0;  // half-resolution pixels
  static PriorPadding for_half_size(int64_t half_height, int64_t half_width);
};

// Everything the branch computes on one half-resolution image (for inspection, e.g. `fslam prior-features`).
struct PriorFeatures {
  FeatureNetOutput feature;
  ContextNetOutput cnet;
};

class PriorBranch : public torch::nn::Module {
 public:
  explicit PriorBranch(PriorBranchOptions options = {});

  // image: [B, 3, H, W] RGB at the working resolution, uint8 or floating point in 0..255; H, W multiples of 8.
  // 2×2 average pooling to half resolution, /255 and ImageNet normalisation, replicate padding to multiples of 32
  // where H or W is not a multiple of 64 (PriorPadding), then FeatureNet and ContextNet (1/4 heads only), cropped
  // back to the H/8 × W/8 grid. Outputs have the dtype of the weights (see to()).
  PriorOutput forward(const at::Tensor& image) const;
  // forward() in two halves: forward_context(forward_features(image)) == forward(image).
  PriorFeatureStage forward_features(const at::Tensor& image) const;
  PriorOutput forward_context(const PriorFeatureStage& stage) const;

  // image_half: [B, 3, h, w] floating point in 0..255 (already at the prior's resolution; h, w multiples of 32):
  // all scales of FeatureNet and ContextNet (levels 1/4, 1/8, 1/16 of h×w), raw head outputs.
  PriorFeatures features(const at::Tensor& image_half, TensorTaps* taps = nullptr) const;

  // /255 then (x − mean) / std with ImageNet's mean (0.485, 0.456, 0.406) and std (0.229, 0.224, 0.225).
  static at::Tensor normalize_image(const at::Tensor& image_0_255);

  void train(bool on = true) override;  // stays in eval mode

  // Inference precision. at::kFloat (the default) runs in the weights' dtype (float32, or float64 after
  // to(at::kDouble)). at::kHalf / at::kBFloat16 run forward() and features() under CUDA autocast (convolutions and
  // matrix products in the reduced type on float32 weights, normalisations and softmax in float32) and return
  // float32 outputs; they need float32 weights on a CUDA device, otherwise forward() / features() throw
  // fslam::Error (no silent CPU fallback: move the branch to CUDA or set at::kFloat).
  void set_inference_dtype(at::ScalarType dtype);
  at::ScalarType inference_dtype() const { return inference_dtype_; }

  const PriorBranchOptions& options() const { return options_; }
  const FeatureNet& feature_net() const { return *feature_; }
  const ContextNet& context_net() const { return *cnet_; }

 private:
  struct Attention;
  // Throws unless the weights allow the inference dtype (reduced types: float32 weights on CUDA).
  void check_inference_dtype() const;

  PriorBranchOptions options_;
  at::ScalarType inference_dtype_ = at::kFloat;
  std::shared_ptr<FeatureNet> feature_;
  std::shared_ptr<ContextNet> cnet_;
  std::shared_ptr<Attention> attention_;
};

}  // namespace fslam::net::prior
