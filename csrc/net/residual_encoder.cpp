#include "fslam/net/residual_encoder.h"

#include <ATen/ATen.h>
#include <torch/nn/init.h>

#include "fslam/util/check.h"

namespace fslam::net {
namespace {

constexpr int64_t kBaseDim = 32;

torch::nn::Conv2d conv(int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t padding) {
  torch::nn::Conv2d layer(torch::nn::Conv2dOptions(in, out, kernel).stride(stride).padding(padding));
  // He initialisation as DROID-SLAM (fan_out, ReLU).
  torch::nn::init::kaiming_normal_(layer->weight, 0.0, torch::kFanOut, torch::kReLU);
  return layer;
}

}  // namespace

at::Tensor instance_norm(const at::Tensor& x) {
  return at::instance_norm(x, {}, {}, {}, {}, /*use_input_stats=*/true, 0.1, 1e-5, /*cudnn_enabled=*/false);
}

ResidualBlockImpl::ResidualBlockImpl(int64_t in_planes, int64_t planes, EncoderNorm norm, int64_t stride)
    : norm_(norm) {
  conv1_ = register_module("conv1", conv(in_planes, planes, 3, stride, 1));
  conv2_ = register_module("conv2", conv(planes, planes, 3, 1, 1));
  if (stride != 1) downsample_ = register_module("downsample", conv(in_planes, planes, 1, stride, 0));
}

at::Tensor ResidualBlockImpl::normalize(const at::Tensor& x) const {
  return norm_ == EncoderNorm::kInstance ? instance_norm(x) : x;
}

at::Tensor ResidualBlockImpl::forward(const at::Tensor& x) {
  at::Tensor y = at::relu(normalize(conv1_->forward(x)));
  y = at::relu(normalize(conv2_->forward(y)));
  const at::Tensor skip = downsample_ ? normalize(downsample_->forward(x)) : x;
  return at::relu(skip + y);
}

ResidualEncoderImpl::ResidualEncoderImpl(int64_t output_dim, EncoderNorm norm) : norm_(norm) {
  FSLAM_CHECK(output_dim > 0, "encoder output_dim must be positive, got ", output_dim);
  conv1_ = register_module("conv1", conv(3, kBaseDim, 7, 2, 3));
  auto make_layer = [&](int64_t in, int64_t out, int64_t stride) {
    torch::nn::Sequential layer;
    layer->push_back(ResidualBlock(in, out, norm, stride));
    layer->push_back(ResidualBlock(out, out, norm, 1));
    return layer;
  };
  layer1_ = register_module("layer1", make_layer(kBaseDim, kBaseDim, 1));
  layer2_ = register_module("layer2", make_layer(kBaseDim, 2 * kBaseDim, 2));
  layer3_ = register_module("layer3", make_layer(2 * kBaseDim, 4 * kBaseDim, 2));
  conv2_ = register_module("conv2", conv(4 * kBaseDim, output_dim, 1, 1, 0));
}

at::Tensor ResidualEncoderImpl::forward(const at::Tensor& images) {
  FSLAM_CHECK(images.dim() == 5 && images.size(2) == 3, "images must be [B, N, 3, H, W], got ", images.sizes());
  FSLAM_CHECK(images.size(3) % 8 == 0 && images.size(4) % 8 == 0, "image height and width must be multiples of 8, got ",
              images.size(3), "x", images.size(4));
  const int64_t b = images.size(0), n = images.size(1);
  at::Tensor x = images.flatten(0, 1);
  x = conv1_->forward(x);
  if (norm_ == EncoderNorm::kInstance) x = instance_norm(x);
  x = at::relu(x);
  x = layer3_->forward(layer2_->forward(layer1_->forward(x)));
  x = conv2_->forward(x);
  return x.unflatten(0, {b, n});
}

}  // namespace fslam::net
