// Loss scaling for float16 training, as PyTorch's torch.amp.GradScaler: the loss is multiplied by a scale S before
// the backward so that small gradients survive float16; the gradients are divided by S before clipping and the
// optimiser step; a step whose gradients hold an inf or NaN is skipped and S halved; after `growth_interval` finite
// steps in a row S doubles. Defaults are GradScaler's (S₀ = 2¹⁶, growth 2, backoff 0.5, interval 2000). bfloat16
// has float32's exponent range and needs no scaling.
#pragma once

#include <cstdint>

namespace fslam::train {

struct GradientScalerOptions {
  double initial_scale = 65536.0;  // > 0
  double growth_factor = 2.0;      // > 1
  double backoff_factor = 0.5;     // in (0, 1)
  int64_t growth_interval = 2000;  // ≥ 1
  void check() const;
};

class GradientScaler {
 public:
  explicit GradientScaler(GradientScalerOptions options = {});

  double scale() const { return scale_; }
  // After a step: `found_non_finite` says whether its (scaled) gradients held an inf or NaN on any rank.
  void update(bool found_non_finite);

  // Checkpointed state (restore(scale, growth_tracker) continues the same sequence of scales).
  int64_t growth_tracker() const { return growth_tracker_; }
  void restore(double scale, int64_t growth_tracker);

 private:
  GradientScalerOptions options_;
  double scale_;
  int64_t growth_tracker_ = 0;
};

}  // namespace fslam::train
