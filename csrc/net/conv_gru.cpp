#include "fslam/net/conv_gru.h"

#include <ATen/ATen.h>

#include "fslam/util/check.h"

namespace fslam::net {

ConvGruImpl::ConvGruImpl(int64_t hidden_dim, int64_t input_dim) {
  const int64_t both = hidden_dim + input_dim;
  auto conv3 = [](int64_t in, int64_t out) {
    return torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 3).padding(1));
  };
  auto conv1 = [](int64_t in, int64_t out) { return torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 1)); };
  convz_ = register_module("convz", conv3(both, hidden_dim));
  convr_ = register_module("convr", conv3(both, hidden_dim));
  convq_ = register_module("convq", conv3(both, hidden_dim));
  w_ = register_module("w", conv1(hidden_dim, hidden_dim));
  convz_glo_ = register_module("convz_glo", conv1(hidden_dim, hidden_dim));
  convr_glo_ = register_module("convr_glo", conv1(hidden_dim, hidden_dim));
  convq_glo_ = register_module("convq_glo", conv1(hidden_dim, hidden_dim));
}

at::Tensor ConvGruImpl::forward(const at::Tensor& hidden, const at::Tensor& inputs) {
  FSLAM_CHECK(hidden.dim() == 4 && inputs.dim() == 4 && hidden.size(0) == inputs.size(0) &&
                  hidden.size(2) == inputs.size(2) && hidden.size(3) == inputs.size(3),
              "ConvGru: hidden [M, C, h, w] and inputs [M, C', h, w] must agree, got ", hidden.sizes(), " and ",
              inputs.sizes());
  const at::Tensor hidden_inputs = at::cat({hidden, inputs}, 1);
  const at::Tensor global = (at::sigmoid(w_->forward(hidden)) * hidden).mean({2, 3}, /*keepdim=*/true);
  const at::Tensor z = at::sigmoid(convz_->forward(hidden_inputs) + convz_glo_->forward(global));
  const at::Tensor r = at::sigmoid(convr_->forward(hidden_inputs) + convr_glo_->forward(global));
  const at::Tensor q = at::tanh(convq_->forward(at::cat({r * hidden, inputs}, 1)) + convq_glo_->forward(global));
  return (1 - z) * hidden + z * q;
}

}  // namespace fslam::net
