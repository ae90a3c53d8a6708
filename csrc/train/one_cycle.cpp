#include "fslam/train/one_cycle.h"

#include <cmath>

#include "fslam/util/check.h"

namespace fslam::train {

Anneal parse_anneal(const std::string& name) {
  if (name == "linear") return Anneal::kLinear;
  if (name == "cos") return Anneal::kCos;
  throw Error("unknown anneal strategy '" + name + "' (use linear or cos)");
}

void OneCycleOptions::check() const {
  FSLAM_CHECK(max_lr > 0, "one-cycle max_lr must be > 0, got ", max_lr);
  FSLAM_CHECK(total_steps > 1, "one-cycle total_steps must be > 1, got ", total_steps);
  FSLAM_CHECK(pct_start > 0 && pct_start < 1, "one-cycle pct_start must lie in (0, 1), got ", pct_start);
  FSLAM_CHECK(div_factor > 0 && final_div_factor > 0, "one-cycle div_factor and final_div_factor must be > 0");
  FSLAM_CHECK(pct_start * static_cast<double>(total_steps) - 1 > 0,
              "one-cycle pct_start·total_steps must exceed 1 (the warm-up phase needs a step), got ",
              pct_start * static_cast<double>(total_steps));
}

OneCycleSchedule::OneCycleSchedule(OneCycleOptions options) : options_(options) {
  options_.check();
}

double OneCycleSchedule::lr(int64_t step) const {
  FSLAM_CHECK(step >= 0 && step <= options_.total_steps, "one-cycle step ", step, " outside [0, ", options_.total_steps,
              "]");
  const double initial = options_.max_lr / options_.div_factor;
  const double minimum = initial / options_.final_div_factor;
  const double end1 = options_.pct_start * static_cast<double>(options_.total_steps) - 1;
  const double end2 = static_cast<double>(options_.total_steps - 1);
  const double s = static_cast<double>(step);
  double start_lr, end_lr, pct;
  if (s <= end1) {
    start_lr = initial;
    end_lr = options_.max_lr;
    pct = s / end1;
  } else {
    start_lr = options_.max_lr;
    end_lr = minimum;
    pct = (s - end1) / (end2 - end1);
  }
  if (options_.anneal == Anneal::kLinear) return (end_lr - start_lr) * pct + start_lr;
  return end_lr + (start_lr - end_lr) / 2.0 * (std::cos(M_PI * pct) + 1);
}

}  // namespace fslam::train
