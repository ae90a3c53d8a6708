#include "fslam/slam/network_flow_source.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>

#include <algorithm>

#include "fslam/ba/bundle_adjustment.h"
#include "fslam/corr/alt_corr_block.h"
#include "fslam/corr/corr_block.h"
#include "fslam/geom/projective.h"
#include "fslam/slam/host_sync.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

// Encoding layout: the network's per-frame features, each [128, h, w].
constexpr size_t kDescriptor = 0, kHidden = 1, kInput = 2;

at::Device parameter_device(const net::HybridFlowNet& network) {
  const auto parameters = network->parameters();
  FSLAM_CHECK(!parameters.empty(), "network flow source: the network has no parameters");
  return parameters.front().device();
}

}  // namespace

NetworkFlowSource::NetworkFlowSource(net::HybridFlowNet network, bool half_features)
    : network_(std::move(network)),
      device_(parameter_device(network_)),
      storage_type_(half_features && device_.is_cuda() ? at::kHalf : at::kFloat) {
  network_->eval();
}

at::Tensor NetworkFlowSource::device_images(const data::Frame& frame) {
  // encode_keyframe() follows encode() of the same frame (the same rule as last_): its image is on the device
  // already.
  if (frame.index != last_image_index_ || !last_images_.defined()) {
    last_images_ = upload(frame.image, device_).view({1, 1, 3, frame.height(), frame.width()});
    last_image_index_ = frame.index;
  }
  return last_images_;
}

FrameEncoding NetworkFlowSource::encode(const data::Frame& frame, const at::Tensor& grid_intrinsics) {
  at::NoGradGuard no_grad;
  last_ = network_->encode_descriptor(device_images(frame));
  last_index_ = frame.index;
  // The context slots stay empty until the frame becomes a keyframe.
  return {last_.descriptor[0][0].to(storage_type_).contiguous(), at::Tensor(), at::Tensor()};
}

void NetworkFlowSource::encode_keyframe(const data::Frame& frame, FrameEncoding& encoding) {
  at::NoGradGuard no_grad;
  FSLAM_CHECK(encoding.size() == 3, "network flow source: frame ", frame.index, " has no network encoding");
  const at::Tensor images = device_images(frame);
  if (last_index_ != frame.index) last_ = network_->encode_descriptor(images);
  const auto [hidden, input] = network_->encode_context(images, last_);
  encoding[kHidden] = hidden[0][0].to(storage_type_).contiguous();
  encoding[kInput] = input[0][0].to(storage_type_).contiguous();
  last_index_ = -1;
  last_ = net::DescriptorEncoding{};
  last_image_index_ = -1;
  last_images_ = at::Tensor();
}

net::FrameFeatures NetworkFlowSource::gather(const std::vector<const FrameEncoding*>& encodings) const {
  std::vector<at::Tensor> descriptor, hidden, input;
  for (const FrameEncoding* e : encodings) {
    FSLAM_CHECK(e != nullptr && e->size() == 3, "network flow source: a frame has no network encoding");
    descriptor.push_back((*e)[kDescriptor]);
    // A frame that is not a keyframe has no context; no edge starts from it, so zeros stand in.
    const bool context = (*e)[kHidden].defined();
    hidden.push_back(context ? (*e)[kHidden] : at::zeros_like((*e)[kDescriptor]));
    input.push_back(context ? (*e)[kInput] : at::zeros_like((*e)[kDescriptor]));
  }
  net::FrameFeatures features;
  features.descriptor = at::stack(descriptor).unsqueeze(0).to(at::kFloat);
  features.hidden = at::stack(hidden).unsqueeze(0).to(at::kFloat);
  features.input = at::stack(input).unsqueeze(0).to(at::kFloat);
  return features;
}

double NetworkFlowSource::motion(const FrameEncoding& keyframe, const FrameEncoding& frame,
                                 const at::Tensor& grid_intrinsics) {
  at::NoGradGuard no_grad;
  FSLAM_CHECK(keyframe.size() == 3 && keyframe[kHidden].defined(), "network flow source: the keyframe has no context");
  const int64_t h = keyframe[kDescriptor].size(1), w = keyframe[kDescriptor].size(2);
  const at::TensorOptions f32 = at::TensorOptions().dtype(at::kFloat).device(device_);
  net::GraphState state;
  state.poses = at::zeros({1, 2, 7}, f32);
  state.poses.select(-1, 6).fill_(1.0);
  state.disps = at::ones({1, 2, h, w}, f32);
  state.intrinsics = grid_intrinsics.to(f32).view({1, 1, 4}).expand({1, 2, 4}).contiguous();
  state.ii = at::zeros({1}, f32.dtype(at::kLong));
  state.jj = at::ones({1}, f32.dtype(at::kLong));
  const net::FrameFeatures features = gather({&keyframe, &frame});
  const corr::CorrBlock correlation(features.descriptor, state.ii, state.jj, network_->options().corr);
  // Identity poses and unit depth: the induced flow is 0 and ΔF is the flow estimate. Correlation and update only,
  // as DROID-SLAM's motion_filter.py (no BA, no masks).
  const net::FlowPrediction out = network_->predict_flow(
      state, [&correlation](const at::Tensor& coords) { return correlation(coords); }, features);
  // The one read of a frame that does not become a keyframe: the keyframe decision is the host's.
  return read_double((out.target - out.coords).norm(2, -1).mean());
}

void NetworkFlowSource::update(GraphUpdate& update) {
  at::NoGradGuard no_grad;
  const int64_t e = update.ii.size(0);
  FSLAM_CHECK(static_cast<int64_t>(update.edge_states.size()) == e, "network flow source: ", e, " edges but ",
              update.edge_states.size(), " edge states");
  const net::FrameFeatures features = gather(update.encodings);
  const at::TensorOptions f32 = at::TensorOptions().dtype(at::kFloat).device(device_);
  net::GraphState state;
  state.poses = update.poses.to(f32);
  state.disps = update.disps.to(f32);
  state.intrinsics = update.intrinsics.to(f32);
  FSLAM_CHECK(update.ii.device().is_cpu() && update.jj.device().is_cpu(),
              "network flow source: the update's edges ii, jj must be host tensors, got ", update.ii.device().str());
  // The graph's indices go to the device once per update, without waiting for it.
  state.ii = upload(update.ii.to(at::kLong), device_);
  state.jj = upload(update.jj.to(at::kLong), device_);
  const int64_t h = state.disps.size(2), w = state.disps.size(3);
  // Edges without a state start from their frame's context, a full mask and the induced coordinates (what step()
  // does for a graph that is new as a whole). The projection is made only when an edge needs it.
  const bool any_fresh = std::any_of(update.edge_states.begin(), update.edge_states.end(),
                                     [](const EdgeFlowState* s) { return s == nullptr || !s->hidden.defined(); });
  const at::Tensor coords =
      any_fresh ? geom::project_edges(state.poses, state.disps, state.intrinsics, state.ii, state.jj, false).coords[0]
                : at::Tensor();
  const at::Tensor ii_host = update.ii.to(at::kLong).contiguous();
  const int64_t* source_frame = ii_host.data_ptr<int64_t>();
  std::vector<at::Tensor> hidden, mask, target;
  for (int64_t k = 0; k < e; ++k) {
    const FrameEncoding* source = update.encodings.at(source_frame[k]);
    FSLAM_CHECK(source != nullptr && source->size() == 3 && (*source)[kHidden].defined(), "network flow source: edge ",
                k, " starts from a frame without context (not a keyframe)");
    const EdgeFlowState* s = update.edge_states[k];
    const bool fresh = s == nullptr || !s->hidden.defined();
    hidden.push_back(fresh ? features.hidden[0][source_frame[k]] : s->hidden.to(at::kFloat));
    mask.push_back(fresh ? at::ones({1, h, w}, f32) : s->mask.to(at::kFloat));
    target.push_back(fresh ? coords[k] : s->target);
  }
  state.hidden = at::stack(hidden).unsqueeze(0);
  state.mask = at::stack(mask).unsqueeze(0);
  state.target = at::stack(target).unsqueeze(0);

  const at::Tensor& ii_dev = state.ii;
  const at::Tensor& jj_dev = state.jj;
  ba::BaOptions ba = update.ba;
  // The fused BA runs on CPU and (in a build with its kernels) CUDA tensors; elsewhere the LibTorch-op
  // implementation solves the same problem.
  if (!ba::fused_supports(device_)) ba.implementation = ba::Implementation::kTorch;
  net::BaOnlyEdges inactive;
  if (update.inactive_ii.defined() && update.inactive_ii.numel() > 0) {
    inactive.ii = upload(update.inactive_ii.to(at::kLong), device_);
    inactive.jj = upload(update.inactive_jj.to(at::kLong), device_);
    inactive.target = update.inactive_target.to(f32);
    inactive.weight = update.inactive_weight.to(f32);
  }
  net::StepOutput out;
  if (update.memory_efficient) {
    const corr::AltCorrBlock correlation(features.descriptor, network_->options().corr);
    out = network_->step(
        state, [&](const at::Tensor& c) { return correlation(c, ii_dev, jj_dev); }, features, ba, inactive);
  } else {
    const corr::CorrBlock correlation(features.descriptor, ii_dev, jj_dev, network_->options().corr);
    out = network_->step(
        state, [&correlation](const at::Tensor& c) { return correlation(c); }, features, ba, inactive);
  }
  update.poses = state.poses.to(update.poses.options());
  update.disps = state.disps.to(update.disps.options());
  for (int64_t k = 0; k < e; ++k) {
    EdgeFlowState* s = update.edge_states[k];
    if (s == nullptr) continue;
    s->hidden = state.hidden[0][k].to(storage_type_).clone();
    s->mask = state.mask[0][k].to(storage_type_).clone();
    s->target = state.target[0][k].clone();
    s->weight = out.weight[0][k].to(at::kFloat).clone();
  }
}

}  // namespace fslam::slam
