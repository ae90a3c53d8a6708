// DROID-SLAM's gradient gate on the outputs of the update heads (ΔF, ω, η): the identity in the forward pass; in
// the backward pass every gradient entry with |g| > threshold, and every NaN, is replaced by 0. Kept for fidelity
// with the reference training recipe (DESIGN.md §7): it stops rare exploding BA gradients from reaching the GRU.
// A threshold of 0 turns the gate off (the identity in both passes: the whole-step gradient check needs the true
// gradient).
#pragma once

#include <ATen/core/Tensor.h>

namespace fslam::net {

inline constexpr double kGradientGateThreshold = 0.01;

at::Tensor gradient_gate(const at::Tensor& x, double threshold = kGradientGateThreshold);

}  // namespace fslam::net
