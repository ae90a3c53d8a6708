// The residual CNN encoder of DROID-SLAM (its BasicEncoder): full-resolution image → 1/8 grid.
//
// conv 7×7 stride 2 (32) → norm → ReLU → 2 residual blocks (32) → 2 blocks (64, stride 2) → 2 blocks (128, stride 2)
// → conv 1×1 to `output_dim`. fslam uses it twice: as the trainable adaptation branch of the Hybrid Flow Network
// (instance norm, 128 channels) and, with `prior: none`, as the context encoder (no norm, 256 channels split into
// 128 hidden / 128 input).
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

namespace fslam::net {

enum class EncoderNorm { kInstance, kNone };

// Two 3×3 convolutions with norm and ReLU, and a 1×1 strided projection on the skip path when stride > 1.
class ResidualBlockImpl : public torch::nn::Module {
 public:
  ResidualBlockImpl(int64_t in_planes, int64_t planes, EncoderNorm norm, int64_t stride);
  at::Tensor forward(const at::Tensor& x);

 private:
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr}, downsample_{nullptr};
  EncoderNorm norm_;
  at::Tensor normalize(const at::Tensor& x) const;
};
TORCH_MODULE(ResidualBlock);

class ResidualEncoderImpl : public torch::nn::Module {
 public:
  ResidualEncoderImpl(int64_t output_dim, EncoderNorm norm);
  // images: [B, N, 3, H, W] float (already normalised), H and W multiples of 8 → [B, N, output_dim, H/8, W/8].
  at::Tensor forward(const at::Tensor& images);

 private:
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr};
  torch::nn::Sequential layer1_{nullptr}, layer2_{nullptr}, layer3_{nullptr};
  EncoderNorm norm_;
};
TORCH_MODULE(ResidualEncoder);

// Instance normalisation without affine parameters (InstanceNorm2d's default), used by the encoders.
at::Tensor instance_norm(const at::Tensor& x);

}  // namespace fslam::net
