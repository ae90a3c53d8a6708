// Building blocks of the FoundationStereo prior branch (private to csrc/net/prior).
//
// Each layer owns its parameters under the names PyTorch gives them (`weight`, `bias`, `running_mean`, ...), so that
// the module tree's named_parameters()/named_buffers() equal the official checkpoint's state-dict names. Forward
// passes are plain ATen calls with the reference's numerics (eval mode only: the prior branch is frozen).
#pragma once

#include <ATen/ATen.h>
#include <torch/nn/module.h>

#include <map>
#include <memory>
#include <string>

namespace fslam::net::prior::detail {

// Intermediate tensors recorded by name for the parity test (nullptr: nothing recorded).
using Taps = std::map<std::string, at::Tensor>;
inline void tap(Taps* taps, const std::string& name, const at::Tensor& t) {
  if (taps != nullptr) (*taps)[name] = t;
}

// An empty container module: children are registered as "0", "1", ... (nn.Sequential / nn.ModuleList naming).
struct Container : torch::nn::Module {
  template <typename M>
  std::shared_ptr<M> add(const std::string& name, std::shared_ptr<M> m) {
    return register_module(name, std::move(m));
  }
};

// nn.Conv2d (square kernel, zero padding); `groups` = channels for depthwise convolutions.
struct Conv2d : torch::nn::Module {
  Conv2d(int64_t in, int64_t out, int64_t kernel, int64_t stride = 1, int64_t padding = 0, bool bias = true,
         int64_t groups = 1);
  at::Tensor forward(const at::Tensor& x) const;
  at::Tensor weight, bias;
  int64_t stride, padding, groups;
};

// nn.ConvTranspose2d (square kernel).
struct ConvTranspose2d : torch::nn::Module {
  ConvTranspose2d(int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t padding, bool bias);
  at::Tensor forward(const at::Tensor& x) const;
  at::Tensor weight, bias;
  int64_t stride, padding;
};

// nn.Linear over the last dimension.
struct Linear : torch::nn::Module {
  Linear(int64_t in, int64_t out, bool bias = true);
  at::Tensor forward(const at::Tensor& x) const;
  at::Tensor weight, bias;
};

// nn.LayerNorm over the last dimension (affine), eps 1e-6 throughout the prior branch.
struct LayerNorm : torch::nn::Module {
  explicit LayerNorm(int64_t dim, double eps = 1e-6);
  at::Tensor forward(const at::Tensor& x) const;
  at::Tensor weight, bias;
  double eps;
};

// timm's LayerNorm2d: LayerNorm over the channels of an NCHW tensor (permute, normalise, permute back).
struct LayerNorm2d : LayerNorm {
  using LayerNorm::LayerNorm;
  at::Tensor forward(const at::Tensor& x) const;
};

// nn.BatchNorm2d in eval mode (running statistics, eps 1e-5); buffers running_mean, running_var,
// num_batches_tracked (int64, unused).
struct BatchNorm2d : torch::nn::Module {
  explicit BatchNorm2d(int64_t channels);
  at::Tensor forward(const at::Tensor& x) const;
  at::Tensor weight, bias, running_mean, running_var, num_batches_tracked;
};

// nn.InstanceNorm2d(affine=False, track_running_stats=False): per-sample, per-channel statistics, eps 1e-5.
at::Tensor instance_norm2d(const at::Tensor& x);
// nn.LeakyReLU() (slope 0.01).
at::Tensor leaky_relu_01(const at::Tensor& x);
// F.interpolate(mode='bilinear') to `size`.
at::Tensor resize_bilinear(const at::Tensor& x, int64_t h, int64_t w, bool align_corners);

enum class Norm { kBatch, kInstance };

// FoundationStereo's core/extractor.py ResidualBlock: conv3×3(stride) → norm → ReLU → conv3×3 → norm → ReLU, plus a
// skip path (1×1 conv(stride) → norm3) when the shape changes; output ReLU(skip + y). With batch norm the skip's
// norm is the same module as norm3, so the state dict holds it twice (`norm3.*` and `downsample.1.*`).
struct ResidualBlock : torch::nn::Module {
  ResidualBlock(int64_t in_planes, int64_t planes, Norm norm, int64_t stride = 1);
  at::Tensor forward(const at::Tensor& x) const;
  std::shared_ptr<Conv2d> conv1, conv2, down_conv;
  std::shared_ptr<BatchNorm2d> norm1, norm2, norm3;  // batch norm only
  Norm norm;
  at::Tensor apply_norm(const std::shared_ptr<BatchNorm2d>& bn, const at::Tensor& x) const;
};

// Freezes every parameter and buffer of `m` (requires_grad = false) and puts it in eval mode.
void freeze(torch::nn::Module& m);

}  // namespace fslam::net::prior::detail
