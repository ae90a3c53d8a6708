// The one-cycle learning-rate schedule, reproducing PyTorch's OneCycleLR (two phases, cycle_momentum = false).
//
// initial = max_lr / div_factor, min = initial / final_div_factor. Phase 1 runs from step 0 to
// e1 = pct_start·total_steps − 1 (initial → max_lr), phase 2 from e1 to e2 = total_steps − 1 (max_lr → min); at
// step s in a phase [a, b], pct = (s − a)/(b − a) and lr = anneal(start, end, pct) with
//   linear: start + (end − start)·pct,   cos: end + (start − end)/2·(cos(π·pct) + 1).
// Step s is the learning rate used by the (s+1)-th optimiser step (PyTorch's scheduler after s calls to step()).
#pragma once

#include <cstdint>
#include <string>

namespace fslam::train {

enum class Anneal { kLinear, kCos };
Anneal parse_anneal(const std::string& name);  // "linear" | "cos"

struct OneCycleOptions {
  double max_lr = 3.5e-4;
  int64_t total_steps = 300000;
  double pct_start = 0.01;
  double div_factor = 25.0;
  double final_div_factor = 1e4;
  Anneal anneal = Anneal::kCos;  // PyTorch's OneCycleLR default, which DROID-SLAM's train.py keeps
  void check() const;
};

class OneCycleSchedule {
 public:
  explicit OneCycleSchedule(OneCycleOptions options);
  // The learning rate at step s, 0 ≤ s ≤ total_steps (PyTorch raises past total_steps; so do we).
  double lr(int64_t step) const;
  const OneCycleOptions& options() const { return options_; }

 private:
  OneCycleOptions options_;
};

}  // namespace fslam::train
