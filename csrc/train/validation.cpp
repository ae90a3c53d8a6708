#include "fslam/train/validation.h"

#include <ATen/ATen.h>

#include <chrono>
#include <random>

#include "fslam/net/convex_upsample.h"
#include "fslam/train/losses.h"
#include "fslam/train/trainer.h"
#include "fslam/util/check.h"

namespace fslam::train {

Validator::Validator(std::shared_ptr<const data::TartanAirDataset> dataset, data::ClipOptions clip, int64_t clips,
                     uint64_t seed) {
  FSLAM_CHECK(dataset != nullptr && !dataset->sequences().empty(),
              "validation: the dataset has no validation "
              "sequence (list them in data.validation or <root>/validation.txt)");
  FSLAM_CHECK(clips >= 1, "train.validation_clips must be >= 1, got ", clips);
  clip.augment = false;
  clip.still_probability = 0;  // the fixed validation set stays DROID-SLAM's clips, comparable across recipes
  clip.check();
  std::mt19937_64 rng(seed);
  data::SamplerStats stats;
  for (int64_t k = 0; k < clips; ++k) clips_.push_back(data::sample_clip(*dataset, clip, rng, stats));
}

ValidationReport Validator::evaluate(net::HybridFlowNet& model, int64_t iterations) const {
  FSLAM_CHECK(iterations >= 1, "validation: iterations must be >= 1, got ", iterations);
  const auto start = std::chrono::steady_clock::now();
  const bool was_training = model->is_training();
  model->eval();
  at::NoGradGuard no_grad;
  ValidationReport report;
  for (const data::Clip& clip : clips_) {
    TrainBatch batch;
    batch.images = clip.images.unsqueeze(0);
    batch.poses = clip.poses.unsqueeze(0);
    batch.disps = clip.disps.unsqueeze(0);
    batch.intrinsics = clip.intrinsics.unsqueeze(0);
    batch.ii = clip.ii;
    batch.jj = clip.jj;
    batch = batch_on_device(batch, model->parameters().front().device());
    net::GraphState state = initial_graph_state(batch);
    at::Tensor upmask;
    run_graph_iterations(model, batch, state, iterations,
                         [&](int64_t, const net::GraphState&, const net::StepOutput& out) { upmask = out.upmask; });
    const PoseLoss pose = geodesic_pose_loss(batch.poses, state.poses, batch.ii, batch.jj);
    const FlowLoss flow = flow_loss(batch.poses, batch.disps, state.poses, net::upsample_disparity(state.disps, upmask),
                                    batch.intrinsics);
    report.rotation_error_deg += pose.rotation_error_deg;
    report.translation_error += pose.translation_error;
    report.flow_epe += flow.epe;
    ++report.clips;
  }
  report.rotation_error_deg /= static_cast<double>(report.clips);
  report.translation_error /= static_cast<double>(report.clips);
  report.flow_epe /= static_cast<double>(report.clips);
  model->train(was_training);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace fslam::train
