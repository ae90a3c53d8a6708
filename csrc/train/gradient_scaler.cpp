#include "fslam/train/gradient_scaler.h"

#include <cmath>

#include "fslam/util/check.h"

namespace fslam::train {

void GradientScalerOptions::check() const {
  FSLAM_CHECK(initial_scale > 0 && std::isfinite(initial_scale), "gradient scaler: initial scale must be > 0, got ",
              initial_scale);
  FSLAM_CHECK(growth_factor > 1, "gradient scaler: growth factor must be > 1, got ", growth_factor);
  FSLAM_CHECK(backoff_factor > 0 && backoff_factor < 1, "gradient scaler: backoff factor must lie in (0, 1), got ",
              backoff_factor);
  FSLAM_CHECK(growth_interval >= 1, "gradient scaler: growth interval must be >= 1, got ", growth_interval);
}

GradientScaler::GradientScaler(GradientScalerOptions options) : options_(options), scale_(options.initial_scale) {
  options_.check();
}

void GradientScaler::update(bool found_non_finite) {
  if (found_non_finite) {
    scale_ *= options_.backoff_factor;
    growth_tracker_ = 0;
    return;
  }
  if (++growth_tracker_ == options_.growth_interval) {
    scale_ *= options_.growth_factor;
    growth_tracker_ = 0;
  }
}

void GradientScaler::restore(double scale, int64_t growth_tracker) {
  FSLAM_CHECK(scale > 0 && std::isfinite(scale), "gradient scaler: restored scale must be > 0, got ", scale);
  FSLAM_CHECK(growth_tracker >= 0 && growth_tracker < options_.growth_interval,
              "gradient scaler: restored growth tracker must lie in [0, ", options_.growth_interval, "), got ",
              growth_tracker);
  scale_ = scale;
  growth_tracker_ = growth_tracker;
}

}  // namespace fslam::train
