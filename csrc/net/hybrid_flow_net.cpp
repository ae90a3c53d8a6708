#include "fslam/net/hybrid_flow_net.h"

#include <ATen/ATen.h>
#include <ATen/record_function.h>
#include <c10/core/GradMode.h>

#include <tuple>

#include "fslam/device/upload.h"
#include "fslam/geom/projective.h"
#include "fslam/net/autocast.h"
#include "fslam/util/check.h"

namespace fslam::net {
namespace {

constexpr int64_t kDescriptorDim = 128;

// Scatters per-frame rows [B, U, ...] of the frames `frames` into [B, N, ...] (zeros elsewhere).
at::Tensor scatter_frames(const at::Tensor& rows, const at::Tensor& frames, int64_t n) {
  std::vector<int64_t> shape = rows.sizes().vec();
  shape[1] = n;
  return at::zeros(shape, rows.options()).index_copy(1, device::upload(frames, rows.device()), rows);
}

void check_graph_state(const GraphState& state) {
  FSLAM_CHECK(state.poses.defined() && state.disps.defined() && state.intrinsics.defined() && state.ii.defined() &&
                  state.jj.defined(),
              "HybridFlowNet::step: the graph state needs poses, disps, intrinsics, ii and jj");
}

}  // namespace

PriorKind parse_prior_kind(const std::string& name) {
  if (name == "foundationstereo") return PriorKind::kFoundationStereo;
  if (name == "none") return PriorKind::kNone;
  throw Error("unknown prior '" + name + "' (use foundationstereo or none)");
}

std::string prior_kind_name(PriorKind kind) {
  return kind == PriorKind::kNone ? "none" : "foundationstereo";
}

at::Tensor normalize_images(const at::Tensor& images, at::ScalarType dtype) {
  FSLAM_CHECK(images.dim() == 5 && images.size(2) == 3, "images must be [B, N, 3, H, W], got ", images.sizes());
  const at::Tensor x = images.to(dtype) / 255.0;
  // Made on the host in x's dtype, then uploaded without waiting (at::tensor with CUDA options copies from pageable
  // memory: a synchronisation).
  const at::TensorOptions host = x.options().device(at::kCPU);
  const at::Tensor mean = device::upload(at::tensor({0.485, 0.456, 0.406}, host), x.device()).view({1, 1, 3, 1, 1});
  const at::Tensor std = device::upload(at::tensor({0.229, 0.224, 0.225}, host), x.device()).view({1, 1, 3, 1, 1});
  return (x - mean) / std;
}

HybridFlowNetImpl::HybridFlowNetImpl(HybridFlowNetOptions options) : options_(std::move(options)) {
  options_.check();
  adaptation_ = register_module("adaptation", ResidualEncoder(kDescriptorDim, EncoderNorm::kInstance));
  if (options_.prior == PriorKind::kNone) {
    context_encoder_ = register_module("context", ResidualEncoder(kHiddenDim + kContextDim, EncoderNorm::kNone));
  } else {
    prior_ = register_module("prior", std::make_shared<prior::PriorBranch>());
    fusion_ = register_module("fusion",
                              DescriptorFusion(kDescriptorDim, kDescriptorDim, kDescriptorDim, options_.fusion_blocks));
  }
  update_ = register_module("update", UpdateOperator(options_.corr.channels(), options_.gradient_gate));
}

FrameFeatures HybridFlowNetImpl::encode(const at::Tensor& images) {
  DescriptorEncoding descriptor = encode_descriptor(images);
  FrameFeatures features;
  std::tie(features.hidden, features.input) = encode_context(images, descriptor);
  features.descriptor = std::move(descriptor.descriptor);
  return features;
}

// The stages are user scopes for the benchmarks (fslam/net/stage_profiler.h).
DescriptorEncoding HybridFlowNetImpl::encode_descriptor(const at::Tensor& images) {
  const at::Tensor normalized = normalize_images(images, compute_dtype());
  at::Tensor adaptation;
  {
    RECORD_USER_SCOPE("fslam::adaptation encode");
    const CudaAutocastScope autocast(autocast_dtype_);
    adaptation = adaptation_->forward(normalized).to(compute_dtype());
  }
  DescriptorEncoding out;
  if (prior_ == nullptr) {
    out.descriptor = adaptation;
    return out;
  }
  const int64_t b = images.size(0), n = images.size(1);
  {
    RECORD_USER_SCOPE("fslam::prior encode");
    out.prior = prior_->forward_features(images.flatten(0, 1));  // frozen: no graph
  }
  RECORD_USER_SCOPE("fslam::descriptor fusion");
  const CudaAutocastScope autocast(autocast_dtype_);
  out.descriptor =
      fusion_->forward(out.prior.features, adaptation.flatten(0, 1)).to(compute_dtype()).unflatten(0, {b, n});
  return out;
}

std::pair<at::Tensor, at::Tensor> HybridFlowNetImpl::encode_context(const at::Tensor& images,
                                                                    const DescriptorEncoding& encoding) {
  if (prior_ == nullptr) {
    RECORD_USER_SCOPE("fslam::context encode");
    at::Tensor context;
    {
      const CudaAutocastScope autocast(autocast_dtype_);
      context = context_encoder_->forward(normalize_images(images, compute_dtype())).to(compute_dtype());
    }
    return {at::tanh(context.narrow(2, 0, kHiddenDim)), at::relu(context.narrow(2, kHiddenDim, kContextDim))};
  }
  RECORD_USER_SCOPE("fslam::prior context");
  const int64_t b = images.size(0), n = images.size(1);
  const prior::PriorOutput geometry = prior_->forward_context(encoding.prior);  // frozen: no graph
  return {geometry.hidden.unflatten(0, {b, n}), geometry.context.unflatten(0, {b, n})};
}

void HybridFlowNetImpl::set_autocast_dtype(at::ScalarType dtype) {
  FSLAM_CHECK(dtype == at::kFloat || dtype == at::kHalf || dtype == at::kBFloat16,
              "HybridFlowNet: autocast dtype must be float32, float16 or bfloat16, got ", c10::toString(dtype));
  autocast_dtype_ = dtype;
}

StepOutput HybridFlowNetImpl::step(GraphState& state, const corr::CorrBlock& correlation,
                                   const FrameFeatures& features) {
  return step(
      state, [&correlation](const at::Tensor& coords) { return correlation(coords); }, features, options_.ba);
}

FlowPrediction HybridFlowNetImpl::predict_flow(const GraphState& state, const CorrelationLookup& correlation,
                                               const FrameFeatures& features) {
  check_graph_state(state);
  const int64_t b = state.disps.size(0), n = state.disps.size(1), h = state.disps.size(2), w = state.disps.size(3);
  const int64_t e = state.ii.size(0);
  FSLAM_CHECK(features.input.dim() == 5 && features.input.size(0) == b && features.input.size(1) == n &&
                  features.input.size(3) == h && features.input.size(4) == w,
              "HybridFlowNet::step: features [", b, ", ", n, ", C, ", h, ", ", w, "] expected, got ",
              features.input.sizes());
  const at::Tensor ii_dev = state.ii.to(state.disps.device());
  const at::Tensor hidden = state.hidden.defined() ? state.hidden : features.hidden.index_select(1, ii_dev);
  const at::Tensor mask = state.mask.defined() ? state.mask : at::ones({b, e, 1, h, w}, state.disps.options());

  const geom::EdgeProjection projection =
      geom::project_edges(state.poses.detach(), state.disps.detach(), state.intrinsics, state.ii, state.jj, false);
  const at::Tensor coords1 = projection.coords.detach();
  const at::Tensor coords0 = geom::pixel_grid(h, w, coords1.options());
  const at::Tensor previous_target = state.target.defined() ? state.target.detach() : coords1;

  at::Tensor corr;
  {
    RECORD_USER_SCOPE("fslam::correlation lookup");
    corr = correlation(coords1);
  }
  const at::Tensor motion = at::cat({coords1 - coords0, previous_target - coords1}, -1)
                                .permute({0, 1, 4, 2, 3})
                                .clamp(-options_.motion_clamp, options_.motion_clamp);
  UpdateOutput update;
  {
    RECORD_USER_SCOPE("fslam::update operator");
    const CudaAutocastScope autocast(autocast_dtype_);
    update = update_->forward(hidden, features.input.index_select(1, ii_dev), corr, motion, mask, state.ii);
    for (at::Tensor* t : {&update.hidden, &update.delta, &update.weight, &update.eta, &update.upmask}) {
      *t = t->to(compute_dtype());
    }
  }
  FlowPrediction prediction;
  prediction.coords = coords1;
  prediction.target = coords1 + update.delta;
  prediction.weight = update.weight;
  prediction.eta = scatter_frames(update.eta, update.frames, n);
  prediction.upmask = scatter_frames(update.upmask, update.frames, n);
  prediction.hidden = update.hidden;
  return prediction;
}

StepOutput HybridFlowNetImpl::step(GraphState& state, const CorrelationLookup& correlation,
                                   const FrameFeatures& features, const ba::BaOptions& ba_options,
                                   const BaOnlyEdges& ba_only) {
  ba_options.check();
  check_graph_state(state);
  // DROID-SLAM's unroll: the geometric state enters each iteration as a constant.
  state.poses = state.poses.detach();
  state.disps = state.disps.detach();
  const FlowPrediction prediction = predict_flow(state, correlation, features);

  StepOutput out;
  out.coords = prediction.coords;
  out.target = prediction.target;
  out.weight = prediction.weight;
  out.eta = prediction.eta;
  out.upmask = prediction.upmask;

  ba::BaProblem problem;
  problem.poses = state.poses;
  problem.disps = state.disps;
  problem.intrinsics = state.intrinsics;
  problem.ii = state.ii;
  problem.jj = state.jj;
  problem.target = out.target;
  problem.weight = out.weight;
  problem.eta = out.eta;
  if (ba_only.ii.defined() && ba_only.ii.numel() > 0) {
    FSLAM_CHECK(ba_only.jj.sizes() == ba_only.ii.sizes() && ba_only.target.defined() && ba_only.weight.defined() &&
                    ba_only.target.size(1) == ba_only.ii.size(0) && ba_only.weight.sizes() == ba_only.target.sizes(),
                "HybridFlowNet::step: BA-only edges need ii, jj [F] and target, weight [B, F, h, w, 2]");
    problem.ii = at::cat({ba_only.ii.to(state.ii.device()), state.ii});
    problem.jj = at::cat({ba_only.jj.to(state.jj.device()), state.jj});
    problem.target = at::cat({ba_only.target.to(out.target.options()), out.target}, 1);
    problem.weight = at::cat({ba_only.weight.to(out.weight.options()), out.weight}, 1);
  }
  ba::BaResult solved;
  {
    RECORD_USER_SCOPE("fslam::BA");
    solved = ba::bundle_adjust(problem, ba_options);
  }
  out.ba_summary = solved.summary;

  {
    RECORD_USER_SCOPE("fslam::reliability masks");
    // Masks carry no gradient (DESIGN.md §7).
    at::NoGradGuard no_grad;
    out.masks = ba::reliability_masks(solved.poses.detach(), solved.disps.detach(), state.intrinsics, state.ii,
                                      state.jj, out.target.detach(), options_.reliability);
  }
  state.poses = solved.poses;
  state.disps = solved.disps;
  state.hidden = prediction.hidden;
  state.mask = out.masks.mask.unsqueeze(2).to(state.disps.scalar_type());
  state.target = out.target;
  return out;
}

}  // namespace fslam::net
