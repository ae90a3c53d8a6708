// The whole training step's gradient (issue 29): the backward pass of the total loss of one run of a clip (every
// update iteration, the BA steps inside them, the pose, residual and flow losses) against central finite differences,
// for weights of every trainable module, in float64 on a tiny rendered clip. The gradient gate is off: what it
// zeroes is, by design, not the gradient.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <string>

#include "fslam/train/trainer.h"
#include "synth_clip.h"

namespace fslam::train {
namespace {

TrainBatch in_float64(TrainBatch batch) {
  batch.poses = batch.poses.to(at::kDouble);
  batch.disps = batch.disps.to(at::kDouble);
  batch.intrinsics = batch.intrinsics.to(at::kDouble);
  return batch;
}

// "update.gru.convz.weight" → "update.gru"; "adaptation.layer1.0.conv1.weight" → "adaptation".
std::string module_of(const std::string& name) {
  const size_t first = name.find('.');
  if (name.compare(0, first, "update") != 0) return name.substr(0, first);
  return name.substr(0, name.find('.', first + 1));
}

// One central and two one-sided differences of f at a weight: where the two one-sided ones disagree, f has a kink
// there (a ReLU whose input is exactly 0, as happens in the first encoder layers on rendered images), and autograd
// returns one of the one-sided derivatives.
struct Differences {
  double central, forward, backward;
};

Differences differences(const std::function<double()>& f, at::Tensor flat, int64_t index, double h) {
  const double w0 = flat[index].item<double>();
  const double base = f();
  flat[index] = w0 + h;
  const double up = f();
  flat[index] = w0 - h;
  const double down = f();
  flat[index] = w0;
  return {(up - down) / (2 * h), (up - base) / h, (base - down) / h};
}

TEST(WholeStepGradient, BackwardMatchesFiniteDifferencesForEveryTrainableModule) {
  trainer_testing::SynthClipOptions clip;
  clip.width = 64;
  clip.height = 64;
  clip.frames = 3;
  const TrainBatch batch = in_float64(trainer_testing::synth_clip(clip));
  at::manual_seed(5);
  net::HybridFlowNetOptions model_options;
  model_options.gradient_gate = 0;
  net::HybridFlowNet model(model_options);
  model->to(at::kDouble);
  // One iteration: with more, the states entering iterations 2… are detached (DROID-SLAM's truncated unroll, by
  // design not the derivative of the unrolled loss), so finite differences of the total loss would differ from it.
  TrainerOptions options;
  options.iterations = 1;
  const net::GraphState initial = initial_graph_state(batch);
  auto loss = [&] { return run_losses(model, batch, initial.poses, initial.disps, options).loss.item<double>(); };

  model->zero_grad();
  run_losses(model, batch, initial.poses, initial.disps, options).loss.backward();

  // Per module: the entry with the largest gradient magnitude.
  std::map<std::string, std::pair<at::Tensor, int64_t>> picks;
  std::map<std::string, double> largest;
  for (const auto& item : model->named_parameters()) {
    const at::Tensor& p = item.value();
    ASSERT_TRUE(p.grad().defined()) << item.key() << " receives no gradient";
    const std::string module = module_of(item.key());
    const at::Tensor g = p.grad().flatten().abs();
    const int64_t top = g.argmax().item<int64_t>();
    if (g[top].item<double>() > largest[module]) {
      largest[module] = g[top].item<double>();
      picks[module] = {p, top};
    }
  }
  // adaptation, context, and the update operator's corr_encoder, motion_encoder, gru, delta, weight, agg_conv1,
  // agg_conv2, eta and upmask.
  ASSERT_EQ(picks.size(), 11u);

  at::NoGradGuard no_grad;
  int64_t kinks = 0;
  for (const auto& [module, pick] : picks) {
    const auto& [p, index] = pick;
    ASSERT_GT(largest[module], 0.0) << module << " has an all-zero gradient";
    const double analytic = p.grad().view({-1})[index].item<double>();
    const Differences d =
        differences(loss, p.view({-1}), index, 1e-6 * std::max(1.0, std::abs(p.view({-1})[index].item<double>())));
    // Central differences: O(h²) truncation and O(ε·|loss|/h) rounding; one-sided ones add O(h·|f''|).
    const double tolerance = 1e-5 * std::abs(analytic) + 1e-9;
    const bool kink = std::abs(d.forward - d.backward) > 1e-3 * std::abs(analytic);
    if (!kink) {
      EXPECT_NEAR(analytic, d.central, tolerance) << module << " entry " << index;
    } else {
      ++kinks;
      EXPECT_TRUE(std::abs(analytic - d.forward) < 1e-4 * std::abs(analytic) ||
                  std::abs(analytic - d.backward) < 1e-4 * std::abs(analytic))
          << module << " entry " << index << " at a kink: backward " << analytic << ", one-sided differences "
          << d.forward << " and " << d.backward;
    }
  }
  EXPECT_LE(kinks, 2) << "most entries must be at smooth points for the check to mean anything";
}

}  // namespace
}  // namespace fslam::train
