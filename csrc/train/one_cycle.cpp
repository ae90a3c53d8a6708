#include "fslam/train/one_cycle.h"

#include <cmath>

#include "fslam/train/options_table.h"
#include "fslam/util/check.h"

namespace fslam::train {

Anneal parse_anneal(const std::string& name) {
  if (name == "linear") return Anneal::kLinear;
  if (name == "cos") return Anneal::kCos;
  throw Error("unknown anneal strategy '" + name + "' (use linear or cos)");
}

const util::OptionTable<OneCycleOptions>& one_cycle_options_table() {
  static const util::OptionTable<OneCycleOptions> table = [] {
    using util::greater_than;
    util::OptionTable<OneCycleOptions> t;
    t.add("max_lr", &OneCycleOptions::max_lr, "the one-cycle schedule's peak learning rate", greater_than(0.0))
        .add("total_steps", &OneCycleOptions::total_steps, "optimiser steps (the one-cycle schedule's length)",
             greater_than<int64_t>(1))
        .add("pct_start", &OneCycleOptions::pct_start, "fraction of the steps spent warming up",
             util::strictly_between(0.0, 1.0))
        .add("div_factor", &OneCycleOptions::div_factor, "the first learning rate is max_lr / this", greater_than(0.0))
        .add("final_div_factor", &OneCycleOptions::final_div_factor, "the last learning rate is the first / this",
             greater_than(0.0))
        .add_enum("anneal", &OneCycleOptions::anneal, {{"cos", Anneal::kCos}, {"linear", Anneal::kLinear}},
                  "cos (PyTorch's OneCycleLR default, DROID-SLAM train.py) | linear")
        .add_rule([](const OneCycleOptions& o, const auto& key) {
          const double warmup = o.pct_start * static_cast<double>(o.total_steps);
          return warmup - 1 > 0
                     ? std::string()
                     : key("pct_start") + " * " + key("total_steps") +
                           " must exceed 1 (the warm-up phase needs a step), got " + util::option_text(warmup);
        });
    return t;
  }();
  return table;
}

void OneCycleOptions::check() const {
  one_cycle_options_table().check(*this, "schedule");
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
