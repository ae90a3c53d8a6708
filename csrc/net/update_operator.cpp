#include "fslam/net/update_operator.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>
#include <torch/nn/modules/activation.h>

#include <algorithm>
#include <vector>

#include "fslam/device/host_read.h"
#include "fslam/device/upload.h"
#include "fslam/util/check.h"

namespace fslam::net {
namespace {

constexpr int64_t kMotionChannels = 4;  // [coords1 − coords0, target − coords1]
constexpr int64_t kMotionFeatures = 64;
// Edges per chunk of the per-edge layers without autograd: about 10 MiB of activations per edge at a 24x32 grid
// (`fslam bench net --parts step`: 553 MiB for 58 edges at 192x256).
constexpr int64_t kInferenceEdgeChunk = 32;

torch::nn::Conv2d conv(int64_t in, int64_t out, int64_t kernel) {
  return torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, kernel).padding(kernel / 2));
}

void check_edge_tensor(const at::Tensor& t, const char* name, int64_t b, int64_t e, int64_t c, int64_t h, int64_t w) {
  FSLAM_CHECK(
      t.dim() == 5 && t.size(0) == b && t.size(1) == e && (c < 0 || t.size(2) == c) && t.size(3) == h && t.size(4) == w,
      "update operator: ", name, " must be [", b, ", ", e, ", ", (c < 0 ? std::string("C") : std::to_string(c)), ", ",
      h, ", ", w, "], got ", t.sizes());
}

}  // namespace

std::pair<at::Tensor, at::Tensor> mean_over_source_frames(const at::Tensor& per_edge, const at::Tensor& ii) {
  FSLAM_CHECK(per_edge.dim() == 5 && ii.dim() == 1 && ii.size(0) == per_edge.size(1),
              "mean_over_source_frames: per_edge [B, E, C, h, w] and ii [E] must agree, got ", per_edge.sizes(),
              " and ", ii.sizes());
  const auto [frames, inverse, counts] =
      at::_unique2(device::read_to_host(ii, ii.scalar_type()), /*sorted=*/true, /*return_inverse=*/true,
                   /*return_counts=*/true);
  const at::Tensor index = device::upload(inverse, per_edge.device());
  std::vector<int64_t> shape = per_edge.sizes().vec();
  shape[1] = frames.size(0);
  const at::Tensor sums = at::zeros(shape, per_edge.options()).index_add(1, index, per_edge);
  const at::Tensor divisor =
      device::upload(counts, per_edge.device()).to(per_edge.scalar_type()).view({1, -1, 1, 1, 1});
  return {sums / divisor, frames};
}

UpdateOperatorImpl::UpdateOperatorImpl(int64_t corr_channels, double gradient_gate)
    : corr_channels_(corr_channels), gradient_gate_(gradient_gate) {
  FSLAM_CHECK(corr_channels > 0, "corr_channels must be positive");
  FSLAM_CHECK(gradient_gate >= 0, "gradient_gate must be >= 0 (0: off), got ", gradient_gate);
  corr_encoder_ = register_module("corr_encoder", torch::nn::Sequential(conv(corr_channels, 128, 1), torch::nn::ReLU(),
                                                                        conv(128, 128, 3), torch::nn::ReLU()));
  motion_encoder_ =
      register_module("motion_encoder", torch::nn::Sequential(conv(kMotionChannels + 1, 128, 7), torch::nn::ReLU(),
                                                              conv(128, kMotionFeatures, 3), torch::nn::ReLU()));
  weight_head_ =
      register_module("weight", torch::nn::Sequential(conv(kHiddenDim, 128, 3), torch::nn::ReLU(), conv(128, 2, 3)));
  delta_head_ =
      register_module("delta", torch::nn::Sequential(conv(kHiddenDim, 128, 3), torch::nn::ReLU(), conv(128, 2, 3)));
  gru_ = register_module("gru", ConvGru(kHiddenDim, kContextDim + 128 + kMotionFeatures));
  agg_conv1_ = register_module("agg_conv1", conv(kHiddenDim, 128, 3));
  agg_conv2_ = register_module("agg_conv2", conv(128, 128, 3));
  eta_head_ = register_module("eta", conv(128, 1, 3));
  upmask_head_ = register_module("upmask", conv(128, kUpsampleChannels, 1));
}

at::Tensor UpdateOperatorImpl::correlation_features(const at::Tensor& corr, const at::Tensor& mask) {
  return corr_encoder_->forward((corr * mask).flatten(0, 1));
}

UpdateOutput UpdateOperatorImpl::forward(const at::Tensor& hidden, const at::Tensor& context, const at::Tensor& corr,
                                         const at::Tensor& motion, const at::Tensor& mask, const at::Tensor& ii) {
  FSLAM_CHECK(hidden.dim() == 5, "update operator: hidden must be [B, E, 128, h, w], got ", hidden.sizes());
  const int64_t b = hidden.size(0), e = hidden.size(1), h = hidden.size(3), w = hidden.size(4);
  check_edge_tensor(hidden, "hidden", b, e, kHiddenDim, h, w);
  check_edge_tensor(context, "context", b, e, kContextDim, h, w);
  check_edge_tensor(corr, "corr", b, e, corr_channels_, h, w);
  check_edge_tensor(motion, "motion", b, e, kMotionChannels, h, w);
  check_edge_tensor(mask, "mask", b, e, 1, h, w);
  FSLAM_CHECK(ii.dim() == 1 && ii.size(0) == e && ii.scalar_type() == at::kLong, "update operator: ii must be int64 [",
              e, "], got ", ii.sizes());

  // The per-edge layers, in chunks of edges when nothing is recorded for a backward pass: each chunk's activations
  // are freed before the next, so the peak follows the chunk, not the graph (a global BA over hundreds of edges).
  // Training keeps one chunk, as autograd holds every activation anyway.
  const int64_t chunk = std::max<int64_t>(1, c10::GradMode::is_enabled() ? e : std::min(e, kInferenceEdgeChunk));
  std::vector<at::Tensor> hiddens, deltas, weights, edge_features_chunks;
  for (int64_t start = 0; start == 0 || start < e; start += chunk) {  // once for a graph without edges
    const int64_t n = std::min(chunk, e - start);
    const auto edges = [&](const at::Tensor& t) { return t.narrow(1, start, n); };
    const at::Tensor corr_features = correlation_features(edges(corr), edges(mask));
    const at::Tensor motion_features = motion_encoder_->forward(at::cat({edges(motion), edges(mask)}, 2).flatten(0, 1));
    const at::Tensor new_hidden = gru_->forward(
        edges(hidden).flatten(0, 1), at::cat({edges(context).flatten(0, 1), corr_features, motion_features}, 1));
    const auto per_edge_field = [&](const at::Tensor& x) { return x.unflatten(0, {b, n}).permute({0, 1, 3, 4, 2}); };
    deltas.push_back(per_edge_field(gradient_gate(delta_head_->forward(new_hidden), gradient_gate_)));
    weights.push_back(per_edge_field(at::sigmoid(gradient_gate(weight_head_->forward(new_hidden), gradient_gate_))));
    edge_features_chunks.push_back(at::relu(agg_conv1_->forward(new_hidden)).unflatten(0, {b, n}));
    hiddens.push_back(new_hidden.unflatten(0, {b, n}));
  }
  const auto join = [](const std::vector<at::Tensor>& parts) {
    return parts.size() == 1 ? parts[0] : at::cat(parts, 1);
  };

  UpdateOutput out;
  out.delta = join(deltas);
  out.weight = join(weights);
  out.hidden = join(hiddens);

  // Per-frame heads: mean over the edges leaving each frame.
  const at::Tensor edge_features = join(edge_features_chunks);
  auto [frame_features, frames] = mean_over_source_frames(edge_features, ii);
  const int64_t u = frames.size(0);
  const at::Tensor features = at::relu(agg_conv2_->forward(frame_features.flatten(0, 1)));
  out.eta = 0.01 * at::softplus(gradient_gate(eta_head_->forward(features), gradient_gate_)).view({b, u, h, w});
  out.upmask = upmask_head_->forward(features).view({b, u, kUpsampleChannels, h, w});
  out.frames = frames;
  return out;
}

}  // namespace fslam::net
