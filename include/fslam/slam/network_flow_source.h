// The network flow source: the Hybrid Flow Network's encoder and its iteration HybridFlowNet::step, unchanged.
//
// encode() runs the descriptor half of the network's encoder on one frame (HybridFlowNet::encode_descriptor: the
// adaptation branch, FeatureNet, the fusion) and keeps the descriptor; encode_keyframe() adds the context (the
// prior's ContextNet on the FeatureNet outputs encode() kept of that frame, or the context encoder), so ContextNet
// runs for keyframes only (fp16 storage when the network is on a GPU and half_features is set). motion() is one update
// of the new frame against the keyframe (a two-frame graph with both poses fixed at the identity and unit inverse
// depth: the induced flow is zero, so the update's ΔF is the network's flow estimate). update() gathers the window's
// features, builds the correlation (the full volume, or the memory-efficient AltCorrBlock for large graphs) and calls
// step() with the call site's BA options.
#pragma once

#include <c10/core/Device.h>
#include <c10/core/ScalarType.h>

#include "fslam/net/hybrid_flow_net.h"
#include "fslam/slam/flow_source.h"

namespace fslam::slam {

class NetworkFlowSource final : public FlowSource {
 public:
  // The network is put into eval mode; its device is that of its parameters.
  NetworkFlowSource(net::HybridFlowNet network, bool half_features);
  FrameEncoding encode(const data::Frame& frame, const at::Tensor& grid_intrinsics) override;
  void encode_keyframe(const data::Frame& frame, FrameEncoding& encoding) override;
  double motion(const FrameEncoding& keyframe, const FrameEncoding& frame, const at::Tensor& grid_intrinsics) override;
  void update(GraphUpdate& update) override;
  std::string name() const override { return "network"; }
  c10::Device device() const override { return device_; }

 private:
  net::FrameFeatures gather(const std::vector<const FrameEncoding*>& encodings) const;

  // The frame's image [1, 1, 3, H, W] uint8 on the device, uploaded once per frame.
  at::Tensor device_images(const data::Frame& frame);

  net::HybridFlowNet network_;
  at::Device device_;
  at::ScalarType storage_type_;
  // The last encoded frame's encoder state, which encode_keyframe() needs when that frame becomes a keyframe.
  int64_t last_index_ = -1;
  net::DescriptorEncoding last_;
  int64_t last_image_index_ = -1;
  at::Tensor last_images_;
};

}  // namespace fslam::slam
