// Convolutional GRU with DROID-SLAM's global-context term.
//
// With h the hidden state and x the concatenated inputs:
//   g = mean over pixels of σ(W·h) ⊙ h                          (a per-channel summary of the whole map)
//   z = σ(conv_z([h, x]) + U_z·g),  r = σ(conv_r([h, x]) + U_r·g)
//   q = tanh(conv_q([r ⊙ h, x]) + U_q·g),  h' = (1 − z) ⊙ h + z ⊙ q
// (3×3 convolutions; W and U_* are 1×1.)
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

namespace fslam::net {

class ConvGruImpl : public torch::nn::Module {
 public:
  ConvGruImpl(int64_t hidden_dim, int64_t input_dim);
  // hidden [M, hidden_dim, h, w], inputs [M, input_dim, h, w] → new hidden [M, hidden_dim, h, w].
  at::Tensor forward(const at::Tensor& hidden, const at::Tensor& inputs);

 private:
  torch::nn::Conv2d convz_{nullptr}, convr_{nullptr}, convq_{nullptr};
  torch::nn::Conv2d w_{nullptr}, convz_glo_{nullptr}, convr_glo_{nullptr}, convq_glo_{nullptr};
};
TORCH_MODULE(ConvGru);

}  // namespace fslam::net
