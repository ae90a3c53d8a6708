// The reliability-aware update operator of the Hybrid Flow Network (paper §"Reliability-aware Flow Refinement",
// DESIGN.md §4 net/): one recurrent update of every edge's flow.
//
// Per edge (i, j), on the 1/8 grid:
//   corr_features = corr_encoder(corr ⊙ M)                 the correlation is masked by the reliability mask M
//   motion_features = motion_encoder([motion, M])          motion = [coords1 − coords0, target − coords1] (±64)
//   hidden' = ConvGRU(hidden, [context_i, corr_features, motion_features])
//   ΔF = delta_head(hidden'), ω = σ(weight_head(hidden'))  (2 channels each; gradient-gated)
// and per frame i, from the mean of the hidden states of the edges leaving i:
//   η = 0.01·softplus(eta_head) (depth damping, gradient-gated), up-sampling weights (8·8·9 channels).
// M = 1 everywhere reproduces DROID-SLAM's operator with one extra (constant) motion channel.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

#include "fslam/net/conv_gru.h"
#include "fslam/net/gradient_gate.h"

namespace fslam::net {

inline constexpr int64_t kHiddenDim = 128;
inline constexpr int64_t kContextDim = 128;
inline constexpr int64_t kUpsampleChannels = 8 * 8 * 9;

struct UpdateOutput {
  at::Tensor hidden;  // [B, E, 128, h, w] new GRU state per edge
  at::Tensor delta;   // [B, E, h, w, 2]  flow revision ΔF (grid pixels)
  at::Tensor weight;  // [B, E, h, w, 2]  confidence ω ∈ (0, 1)
  at::Tensor eta;     // [B, U, h, w]     depth damping of the U distinct source frames (sorted ii)
  at::Tensor upmask;  // [B, U, 576, h, w] convex up-sampling logits per source frame
  at::Tensor frames;  // [U] int64: the source frame of each row of eta / upmask
};

class UpdateOperatorImpl : public torch::nn::Module {
 public:
  // `corr_channels`: levels·(2r+1)² of the correlation lookup (4·49 = 196 by default); `gradient_gate`: the
  // threshold of the heads' gradient gate (gradient_gate.h; 0 = off).
  explicit UpdateOperatorImpl(int64_t corr_channels = 196, double gradient_gate = kGradientGateThreshold);

  // hidden [B, E, 128, h, w], context [B, E, 128, h, w] (the context of each edge's source frame),
  // corr [B, E, corr_channels, h, w], motion [B, E, 4, h, w], mask [B, E, 1, h, w] in [0, 1], ii [E] int64.
  UpdateOutput forward(const at::Tensor& hidden, const at::Tensor& context, const at::Tensor& corr,
                       const at::Tensor& motion, const at::Tensor& mask, const at::Tensor& ii);

  // The correlation features as the aggregator sees them: corr_encoder(corr ⊙ M), [B·E, 128, h, w].
  at::Tensor correlation_features(const at::Tensor& corr, const at::Tensor& mask);

 private:
  int64_t corr_channels_;
  double gradient_gate_;
  torch::nn::Sequential corr_encoder_{nullptr}, motion_encoder_{nullptr};
  torch::nn::Sequential weight_head_{nullptr}, delta_head_{nullptr};
  ConvGru gru_{nullptr};
  torch::nn::Conv2d agg_conv1_{nullptr}, agg_conv2_{nullptr}, eta_head_{nullptr}, upmask_head_{nullptr};
};
TORCH_MODULE(UpdateOperator);

// Mean of per-edge maps [B, E, C, h, w] over the edges that share a source frame: returns ([B, U, C, h, w], the U
// sorted distinct frames). Sums run in edge order, so the result is deterministic.
std::pair<at::Tensor, at::Tensor> mean_over_source_frames(const at::Tensor& per_edge, const at::Tensor& ii);

}  // namespace fslam::net
