// Does training learn at all (issue 29, deliverable 1): one fixed rendered clip, trained on until its flow and poses
// are exact. docs/training.md ("Does it learn") has the measured run and why model.ba.eta_factor is 1/16 here.
#include <gtest/gtest.h>

#include <cstdio>

#include "fslam/train/trainer.h"
#include "synth_clip.h"

namespace fslam::train {
namespace {

TEST(Overfit, OneFixedClipIsLearnedToSubPixelFlowAndSubTenthDegreePoses) {
  trainer_testing::SynthClipOptions clip;
  clip.width = 64;
  clip.height = 64;
  clip.frames = 4;
  const TrainBatch batch = trainer_testing::synth_clip(clip);
  TrainerOptions options;
  options.iterations = 8;
  options.restart_probability = 0;
  options.schedule.total_steps = 300;
  options.schedule.max_lr = 5e-4;
  options.schedule.pct_start = 0.05;
  net::HybridFlowNetOptions model_options;
  // DROID-SLAM's η scale is tuned to a 48×64 grid; the depth block's data term falls with the grid focal length
  // squared, so at this resolution the untrained η would hold every depth in place (docs/training.md).
  model_options.ba.eta_factor = 1.0 / 16.0;
  at::manual_seed(1);
  Trainer trainer(net::HybridFlowNet(model_options), options);
  StepReport first, report;
  for (int64_t step = 0; step < options.schedule.total_steps; ++step) {
    report = trainer.train_step(batch);
    if (step == 0) first = report;
    ASSERT_FALSE(report.skipped) << "step " << step;
    if (step % 25 == 0 || step + 1 == options.schedule.total_steps) {
      std::printf("step %3lld loss %.4f rotation %.4f deg translation %.5f flow EPE %.3f px\n",
                  static_cast<long long>(step), report.loss, report.rotation_error_deg, report.translation_error,
                  report.flow_epe);
      std::fflush(stdout);
    }
  }
  EXPECT_LT(report.flow_epe, 0.5);
  EXPECT_LT(report.rotation_error_deg, 0.1);
  EXPECT_LT(report.rotation_error_deg, first.rotation_error_deg / 20);
}

}  // namespace
}  // namespace fslam::train
