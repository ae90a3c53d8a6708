#include "fslam/train/gradient_scaler.h"

#include <cmath>

#include "fslam/train/options_table.h"
#include "fslam/util/check.h"

namespace fslam::train {

const util::OptionTable<GradientScalerOptions>& gradient_scaler_options_table() {
  static const util::OptionTable<GradientScalerOptions> table = [] {
    using Options = GradientScalerOptions;
    util::OptionTable<Options> t;
    t.add("initial_scale", &Options::initial_scale, "the first loss scale", util::greater_than(0.0))
        .add("growth_factor", &Options::growth_factor, "the scale's factor after growth_interval finite steps",
             util::greater_than(1.0))
        .add("backoff_factor", &Options::backoff_factor, "the scale's factor after a non-finite step",
             util::strictly_between(0.0, 1.0))
        .add("growth_interval", &Options::growth_interval, "finite steps in a row before the scale grows",
             util::at_least<int64_t>(1));
    return t;
  }();
  return table;
}

void GradientScalerOptions::check() const {
  gradient_scaler_options_table().check(*this, "gradient_scaler");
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
