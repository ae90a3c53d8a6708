// The float16 loss scale against torch.amp.GradScaler's update rule (torch/amp/grad_scaler.py, update() through
// _amp_update_scale_): written out here step by step.
#include "fslam/train/gradient_scaler.h"

#include <gtest/gtest.h>

#include <vector>

#include "fslam/util/check.h"

namespace fslam::train {
namespace {

TEST(GradientScaler, FollowsTorchGradScalersGrowthAndBackoff) {
  GradientScalerOptions options;
  options.growth_interval = 3;
  GradientScaler scaler(options);
  EXPECT_EQ(scaler.scale(), 65536.0);
  // The reference rule: an inf/NaN halves the scale and resets the count of finite steps; the growth_interval-th
  // finite step in a row doubles it and resets the count.
  const std::vector<bool> overflow = {true, true, false, false, false, false, true, false, false, false, false};
  double scale = 65536.0;
  int64_t finite_in_row = 0;
  for (size_t k = 0; k < overflow.size(); ++k) {
    if (overflow[k]) {
      scale *= 0.5;
      finite_in_row = 0;
    } else if (++finite_in_row == 3) {
      scale *= 2.0;
      finite_in_row = 0;
    }
    scaler.update(overflow[k]);
    EXPECT_EQ(scaler.scale(), scale) << "after update " << k;
    EXPECT_EQ(scaler.growth_tracker(), finite_in_row) << "after update " << k;
  }
}

TEST(GradientScaler, RestoresItsStateAndRejectsBadValues) {
  GradientScalerOptions options;
  options.growth_interval = 4;
  GradientScaler scaler(options);
  scaler.restore(1024.0, 3);
  scaler.update(false);
  EXPECT_EQ(scaler.scale(), 2048.0);
  EXPECT_EQ(scaler.growth_tracker(), 0);
  EXPECT_THROW(scaler.restore(0.0, 0), fslam::Error);
  EXPECT_THROW(scaler.restore(8.0, 4), fslam::Error);
  options.backoff_factor = 1.0;
  EXPECT_THROW(GradientScaler{options}, fslam::Error);
}

}  // namespace
}  // namespace fslam::train
