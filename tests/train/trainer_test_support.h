// Helpers shared by the trainer and data-parallel tests: the small trainer settings, a model with seeded weights and
// a snapshot of its parameters.
#pragma once

#include <ATen/ATen.h>

#include <cstdint>
#include <vector>

#include "fslam/net/hybrid_flow_net.h"
#include "fslam/train/trainer.h"

namespace fslam::train::trainer_testing {

inline TrainerOptions small_trainer_options() {
  TrainerOptions options;
  options.iterations = 2;
  options.restart_probability = 0.3;
  options.seed =
      2;  // with p = 0.3 this seed restarts step 0 once and not step 1 (the draws depend on seed and step only)
  options.schedule.total_steps = 100;
  options.schedule.pct_start = 0.1;
  return options;
}

inline net::HybridFlowNet seeded_model(uint64_t seed) {
  at::manual_seed(seed);
  return net::HybridFlowNet();
}

inline std::vector<at::Tensor> parameters_of(net::HybridFlowNet& model) {
  std::vector<at::Tensor> out;
  for (const at::Tensor& p : model->parameters()) out.push_back(p.detach().clone());
  return out;
}

}  // namespace fslam::train::trainer_testing
