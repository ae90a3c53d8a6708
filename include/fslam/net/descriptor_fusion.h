// Fusion of the frozen prior's features with the adaptation branch into the matching descriptor (paper §"Hybrid
// Flow Estimation with Geometry Prior"): cat(prior, adaptation) → 3×3 conv → ReLU → residual blocks (instance
// norm) → 1×1 projection. The projection keeps the descriptor signed, as the correlation expects (a residual
// block ends in a ReLU).
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

namespace fslam::net {

class DescriptorFusionImpl : public torch::nn::Module {
 public:
  DescriptorFusionImpl(int64_t prior_dim, int64_t adaptation_dim, int64_t output_dim, int64_t residual_blocks);
  // prior [M, prior_dim, h, w], adaptation [M, adaptation_dim, h, w] → [M, output_dim, h, w].
  at::Tensor forward(const at::Tensor& prior, const at::Tensor& adaptation);

 private:
  int64_t prior_dim_, adaptation_dim_;
  torch::nn::Conv2d merge_{nullptr}, project_{nullptr};
  torch::nn::Sequential blocks_{nullptr};
};
TORCH_MODULE(DescriptorFusion);

}  // namespace fslam::net
