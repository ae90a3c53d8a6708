// The Hybrid Flow Network and its iteration (paper Algorithm 1, DESIGN.md §4 net/ and §7).
//
// encode(): every frame once — the matching descriptor and the context split into the GRU's initial hidden state
// (tanh) and its input (relu). With `prior: foundationstereo` the descriptor fuses the frozen FoundationStereo
// FeatureNet with the adaptation branch and the context is ContextNet's (images: multiples of 8, the prior pads); with
// `prior: none` the descriptor is the adaptation branch alone and a trainable encoder gives the context.
// step(): one iteration of the graph, shared unchanged by training (with gradients) and SLAM (without):
//   1. coords1 = π(T_ji·π⁻¹(u_i, d_i)) from the current poses and depths (DROID-SLAM's reading of F^t); poses, depths
//      and the previous target are detached first (DROID-SLAM's unroll: only the hidden state carries gradient);
//   2. corr = lookup(coords1) masked by the reliability mask M of the previous iteration (1 at the start);
//   3. the update operator gives ΔF, ω, η and up-sampling weights; target = coords1 + ΔF;
//   4. `ba.steps` steps of the Bi-Consistent BA on (target, ω, η);
//   5. new masks M = M_edge·M_node[ii] from the BA's residuals at the new state (no gradient).
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <functional>
#include <string>
#include <utility>

#include "fslam/ba/bundle_adjustment.h"
#include "fslam/ba/options.h"
#include "fslam/ba/reliability.h"
#include "fslam/corr/corr_block.h"
#include "fslam/corr/corr_options.h"
#include "fslam/net/descriptor_fusion.h"
#include "fslam/net/prior/prior_branch.h"
#include "fslam/net/residual_encoder.h"
#include "fslam/net/update_operator.h"

namespace fslam::net {

enum class PriorKind { kFoundationStereo, kNone };
PriorKind parse_prior_kind(const std::string& name);  // "foundationstereo" | "none"; unknown names throw
std::string prior_kind_name(PriorKind kind);

struct HybridFlowNetOptions {
  // Which geometric prior feeds the descriptor and the context (stored in every checkpoint's model config).
  PriorKind prior = PriorKind::kNone;
  corr::CorrOptions corr;
  ba::BaOptions ba;
  ba::ReliabilityOptions reliability;
  // The motion features' inputs are clamped to ±motion_clamp grid pixels (DROID-SLAM: 64). > 0.
  double motion_clamp = 64.0;
  // Residual blocks of the descriptor fusion (prior: foundationstereo). ≥ 0.
  int64_t fusion_blocks = 2;
  // Threshold of the update heads' gradient gate (DROID-SLAM: 0.01; 0 = off, for gradient checks). ≥ 0.
  double gradient_gate = kGradientGateThreshold;
  void check() const;
};

struct FrameFeatures {
  at::Tensor descriptor;  // [B, N, 128, h, w] matching descriptor
  at::Tensor hidden;      // [B, N, 128, h, w] initial GRU state (tanh of the context)
  at::Tensor input;       // [B, N, 128, h, w] GRU input (relu of the context)
};

// encode()'s first half: the matching descriptor, and what the context needs of its computation.
struct DescriptorEncoding {
  at::Tensor descriptor;           // [B, N, 128, h, w]
  prior::PriorFeatureStage prior;  // prior: foundationstereo (FeatureNet's outputs, flattened over B·N)
};

// The state of a frame graph carried across iterations.
struct GraphState {
  at::Tensor poses;       // [B, N, 7] world→camera
  at::Tensor disps;       // [B, N, h, w] inverse depth on the grid
  at::Tensor intrinsics;  // [B, N, 4] on the grid (working-resolution intrinsics / 8)
  at::Tensor ii, jj;      // [E] int64
  at::Tensor hidden;      // [B, E, 128, h, w] GRU state per edge (undefined: taken from FrameFeatures)
  at::Tensor mask;        // [B, E, 1, h, w] reliability mask (undefined: all ones)
  at::Tensor target;      // [B, E, h, w, 2] last target (undefined: none yet)
};

struct StepOutput {
  at::Tensor coords;  // [B, E, h, w, 2] induced coordinates the update started from
  at::Tensor target;  // [B, E, h, w, 2]
  at::Tensor weight;  // [B, E, h, w, 2]
  at::Tensor eta;     // [B, N, h, w] (0 for frames without outgoing edges)
  at::Tensor upmask;  // [B, N, 576, h, w] (0 for frames without outgoing edges)
  ba::ReliabilityMasks masks;
  ba::BaSummary ba_summary;
};

// The update operator's part of one iteration, without BA and masks.
struct FlowPrediction {
  at::Tensor coords;  // [B, E, h, w, 2] induced coordinates the update started from
  at::Tensor target;  // [B, E, h, w, 2] coords + ΔF
  at::Tensor weight;  // [B, E, h, w, 2]
  at::Tensor eta;     // [B, N, h, w]
  at::Tensor upmask;  // [B, N, 576, h, w]
  at::Tensor hidden;  // [B, E, 128, h, w] the GRU's new state
};

// Edges that join a step's BA with given targets and confidences and no update (DROID-SLAM's inactive edges).
struct BaOnlyEdges {
  at::Tensor ii, jj;          // [F] int64 (undefined or empty: none)
  at::Tensor target, weight;  // [B, F, h, w, 2]
};

class HybridFlowNetImpl : public torch::nn::Module {
 public:
  explicit HybridFlowNetImpl(HybridFlowNetOptions options = {});

  // images [B, N, 3, H, W] uint8 RGB (or float 0..255), H and W multiples of 8.
  FrameFeatures encode(const at::Tensor& images);
  // encode() in two halves (the SLAM driver needs the context of keyframes only, as DROID-SLAM's motion filter):
  // encode(images) == {d.descriptor, encode_context(images, d)} with d = encode_descriptor(images). The context is
  // (hidden, input), each [B, N, 128, h, w].
  DescriptorEncoding encode_descriptor(const at::Tensor& images);
  std::pair<at::Tensor, at::Tensor> encode_context(const at::Tensor& images, const DescriptorEncoding& encoding);

  // One iteration; updates `state` (poses, disps, hidden, mask, target) in place and returns what the losses need.
  StepOutput step(GraphState& state, const corr::CorrBlock& correlation, const FrameFeatures& features);
  // The same iteration with any correlation lookup (coords [B, E, h, w, 2] → [B, E, levels·(2r+1)², h, w], e.g. an
  // AltCorrBlock bound to the graph's edges) and the BA options of the call site (SLAM frontend / backend / filler);
  // `ba_only` edges join the BA only (the masks and the outputs are those of the graph's edges).
  using CorrelationLookup = std::function<at::Tensor(const at::Tensor& coords)>;
  StepOutput step(GraphState& state, const CorrelationLookup& correlation, const FrameFeatures& features,
                  const ba::BaOptions& ba_options, const BaOnlyEdges& ba_only = {});

  // Mixed precision of the trainable convolutions (adaptation and context encoders, descriptor fusion, update
  // operator): CUDA autocast with `dtype` (kHalf or kBFloat16; kFloat: off, the default) around each of them, their
  // outputs returned in float32, so the correlation volume, the BA, the masks and the losses see float32 as without
  // it. CPU tensors are unaffected. The frozen prior's precision is its own (PriorBranch::set_inference_dtype).
  void set_autocast_dtype(at::ScalarType dtype);
  at::ScalarType autocast_dtype() const { return autocast_dtype_; }
  // The dtype of the trainable parameters (float32; float64 for the whole-step gradient check): the images are
  // normalised to it and every autocast region returns it.
  at::ScalarType compute_dtype() const { return update_->parameters().front().scalar_type(); }

  // Correlation lookup and update operator of one iteration on `state` (unchanged): what step() feeds its BA. The
  // SLAM motion filter needs only this (DROID-SLAM motion_filter.py: correlation and update, no BA).
  FlowPrediction predict_flow(const GraphState& state, const CorrelationLookup& correlation,
                              const FrameFeatures& features);

  const HybridFlowNetOptions& options() const { return options_; }
  // The frozen prior branch (prior: foundationstereo), or nullptr; load its weights with prior::load_prior_weights.
  std::shared_ptr<prior::PriorBranch> prior_branch() const { return prior_; }

 private:
  HybridFlowNetOptions options_;
  ResidualEncoder adaptation_{nullptr};
  ResidualEncoder context_encoder_{nullptr};   // prior: none
  std::shared_ptr<prior::PriorBranch> prior_;  // prior: foundationstereo
  DescriptorFusion fusion_{nullptr};           // prior: foundationstereo
  UpdateOperator update_{nullptr};
  at::ScalarType autocast_dtype_ = at::kFloat;
};
TORCH_MODULE(HybridFlowNet);

// Images [B, N, 3, H, W] (uint8 or float 0..255) → `dtype`, /255 and ImageNet mean/std normalised.
at::Tensor normalize_images(const at::Tensor& images, at::ScalarType dtype = at::kFloat);

}  // namespace fslam::net
