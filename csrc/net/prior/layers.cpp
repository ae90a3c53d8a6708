#include "layers.h"

namespace fslam::net::prior::detail {

Conv2d::Conv2d(int64_t in, int64_t out, int64_t kernel, int64_t stride_, int64_t padding_, bool with_bias,
               int64_t groups_)
    : stride(stride_), padding(padding_), groups(groups_) {
  weight = register_parameter("weight", at::zeros({out, in / groups_, kernel, kernel}));
  if (with_bias) bias = register_parameter("bias", at::zeros({out}));
}

at::Tensor Conv2d::forward(const at::Tensor& x) const {
  return at::conv2d(x, weight, bias, {stride, stride}, {padding, padding}, {1, 1}, groups);
}

ConvTranspose2d::ConvTranspose2d(int64_t in, int64_t out, int64_t kernel, int64_t stride_, int64_t padding_,
                                 bool with_bias)
    : stride(stride_), padding(padding_) {
  weight = register_parameter("weight", at::zeros({in, out, kernel, kernel}));
  if (with_bias) bias = register_parameter("bias", at::zeros({out}));
}

at::Tensor ConvTranspose2d::forward(const at::Tensor& x) const {
  return at::conv_transpose2d(x, weight, bias, {stride, stride}, {padding, padding});
}

Linear::Linear(int64_t in, int64_t out, bool with_bias) {
  weight = register_parameter("weight", at::zeros({out, in}));
  if (with_bias) bias = register_parameter("bias", at::zeros({out}));
}

at::Tensor Linear::forward(const at::Tensor& x) const {
  return at::linear(x, weight, bias);
}

LayerNorm::LayerNorm(int64_t dim, double eps_) : eps(eps_) {
  weight = register_parameter("weight", at::ones({dim}));
  bias = register_parameter("bias", at::zeros({dim}));
}

at::Tensor LayerNorm::forward(const at::Tensor& x) const {
  return at::layer_norm(x, {weight.size(0)}, weight, bias, eps);
}

at::Tensor LayerNorm2d::forward(const at::Tensor& x) const {
  return LayerNorm::forward(x.permute({0, 2, 3, 1})).permute({0, 3, 1, 2});
}

BatchNorm2d::BatchNorm2d(int64_t channels) {
  weight = register_parameter("weight", at::ones({channels}));
  bias = register_parameter("bias", at::zeros({channels}));
  running_mean = register_buffer("running_mean", at::zeros({channels}));
  running_var = register_buffer("running_var", at::ones({channels}));
  num_batches_tracked = register_buffer("num_batches_tracked", at::zeros({}, at::kLong));
}

at::Tensor BatchNorm2d::forward(const at::Tensor& x) const {
  return at::batch_norm(x, weight, bias, running_mean, running_var, /*training=*/false, /*momentum=*/0.1,
                        /*eps=*/1e-5, /*cudnn_enabled=*/true);
}

at::Tensor instance_norm2d(const at::Tensor& x) {
  return at::instance_norm(x, {}, {}, {}, {}, /*use_input_stats=*/true, /*momentum=*/0.1, /*eps=*/1e-5,
                           /*cudnn_enabled=*/true);
}

at::Tensor leaky_relu_01(const at::Tensor& x) {
  return at::leaky_relu(x, 0.01);
}

at::Tensor resize_bilinear(const at::Tensor& x, int64_t h, int64_t w, bool align_corners) {
  return at::upsample_bilinear2d(x, {h, w}, align_corners);
}

ResidualBlock::ResidualBlock(int64_t in_planes, int64_t planes, Norm norm_, int64_t stride) : norm(norm_) {
  conv1 = register_module("conv1", std::make_shared<Conv2d>(in_planes, planes, 3, stride, 1));
  conv2 = register_module("conv2", std::make_shared<Conv2d>(planes, planes, 3, 1, 1));
  const bool project = !(stride == 1 && in_planes == planes);
  if (norm == Norm::kBatch) {
    norm1 = register_module("norm1", std::make_shared<BatchNorm2d>(planes));
    norm2 = register_module("norm2", std::make_shared<BatchNorm2d>(planes));
    if (project) norm3 = register_module("norm3", std::make_shared<BatchNorm2d>(planes));
  }
  if (project) {
    auto downsample = register_module("downsample", std::make_shared<Container>());
    down_conv = downsample->add("0", std::make_shared<Conv2d>(in_planes, planes, 1, stride, 0));
    if (norm3) downsample->add("1", norm3);  // the same module: aliased state-dict entries
  }
}

at::Tensor ResidualBlock::apply_norm(const std::shared_ptr<BatchNorm2d>& bn, const at::Tensor& x) const {
  return norm == Norm::kBatch ? bn->forward(x) : instance_norm2d(x);
}

at::Tensor ResidualBlock::forward(const at::Tensor& x) const {
  at::Tensor y = at::relu(apply_norm(norm1, conv1->forward(x)));
  y = at::relu(apply_norm(norm2, conv2->forward(y)));
  at::Tensor skip = x;
  if (down_conv) skip = apply_norm(norm3, down_conv->forward(x));
  return at::relu(skip + y);
}

void freeze(torch::nn::Module& m) {
  for (auto& p : m.parameters()) p.set_requires_grad(false);
  for (auto& b : m.buffers()) b.set_requires_grad(false);
  m.eval();
}

}  // namespace fslam::net::prior::detail
