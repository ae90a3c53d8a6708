#include "fslam/train/one_cycle.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "fslam/util/check.h"

namespace fslam::train {
namespace {

std::string venv_python() {
  if (const char* python = std::getenv("FSLAM_PYTHON")) return python;
  const char* home = std::getenv("HOME");
  return home ? std::string(home) + "/.cache/fslam/venv/bin/python" : "";
}

const std::vector<int64_t> kSteps = {0, 1, 2, 5, 9, 10, 11, 50, 500, 998, 999};

// Learning rates of PyTorch's own OneCycleLR at kSteps for each option set (one Python process: importing torch
// dominates), or empty when PyTorch is not available.
std::vector<std::vector<double>> pytorch_one_cycle(const std::vector<OneCycleOptions>& option_sets) {
  const std::string python = venv_python();
  if (python.empty() || !std::filesystem::exists(python)) return {};
  std::ostringstream script;
  script << "import torch\n"
         << "want = set([";
  for (const int64_t step : kSteps) script << step << ",";
  script << "])\n";
  for (const OneCycleOptions& o : option_sets) {
    script << "p = torch.nn.Parameter(torch.zeros(1))\n"
           << "opt = torch.optim.AdamW([p], lr=" << o.max_lr << ")\n"
           << "s = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=" << o.max_lr << ", total_steps=" << o.total_steps
           << ", pct_start=" << o.pct_start << ", div_factor=" << o.div_factor
           << ", final_div_factor=" << o.final_div_factor << ", anneal_strategy='"
           << (o.anneal == Anneal::kLinear ? "linear" : "cos") << "', cycle_momentum=False)\n"
           << "for k in range(" << kSteps.back() + 1 << "):\n"
           << "    if k in want: print(repr(s.get_last_lr()[0]))\n"
           << "    opt.step(); s.step()\n";
  }
  const std::string command = python + " -c \"" + script.str() + "\" 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return {};
  std::vector<double> values;
  char line[128];
  while (std::fgets(line, sizeof(line), pipe) != nullptr) values.push_back(std::strtod(line, nullptr));
  if (pclose(pipe) != 0) return {};
  std::vector<std::vector<double>> per_set;
  for (size_t k = 0; k + kSteps.size() <= values.size(); k += kSteps.size()) {
    per_set.emplace_back(values.begin() + k, values.begin() + k + kSteps.size());
  }
  return per_set;
}

TEST(OneCycle, LinearAndCosMatchPyTorch) {
  OneCycleOptions linear;
  linear.total_steps = 1000;
  linear.anneal = Anneal::kLinear;
  OneCycleOptions cosine = linear;
  cosine.pct_start = 0.3;
  cosine.anneal = Anneal::kCos;
  const std::vector<OneCycleOptions> option_sets = {linear, cosine};
  const auto reference = pytorch_one_cycle(option_sets);
  if (reference.empty()) GTEST_SKIP() << "PyTorch (the venv python) is not available to compute the reference";
  ASSERT_EQ(reference.size(), option_sets.size());
  for (size_t set = 0; set < option_sets.size(); ++set) {
    const OneCycleSchedule schedule(option_sets[set]);
    for (size_t k = 0; k < kSteps.size(); ++k) {
      EXPECT_NEAR(schedule.lr(kSteps[k]), reference[set][k], 1e-12 * option_sets[set].max_lr)
          << "option set " << set << ", step " << kSteps[k];
    }
  }
}

// The default is PyTorch's anneal_strategy='cos' (DROID-SLAM's train.py passes none). Hand values: max_lr 1,
// 85 steps, pct_start 0.2, so phase 1 is steps 0..16 and phase 2 16..84; both probes sit at pct = 1/4:
// lr(4) = 1 + (0.04 − 1)/2·(cos(π/4) + 1), lr(33) = 4e-6 + (1 − 4e-6)/2·(cos(π/4) + 1).
TEST(OneCycle, DefaultAnnealIsCos) {
  OneCycleOptions options;
  EXPECT_EQ(options.anneal, Anneal::kCos);
  options.max_lr = 1.0;
  options.total_steps = 85;
  options.pct_start = 0.2;
  const OneCycleSchedule schedule(options);
  EXPECT_NEAR(schedule.lr(4), 0.18058875, 1e-7);
  EXPECT_NEAR(schedule.lr(33), 0.85355400, 1e-7);
}

TEST(OneCycle, EndpointsFollowTheFactors) {
  OneCycleOptions options;
  options.total_steps = 300000;
  const OneCycleSchedule schedule(options);
  // cos annealing (the default) reaches its endpoints through end + (start − end)/2·(cos + 1): to rounding.
  EXPECT_NEAR(schedule.lr(0), 3.5e-4 / 25, 1e-12 * 3.5e-4);
  EXPECT_NEAR(schedule.lr(2999), 3.5e-4, 1e-12 * 3.5e-4);  // pct_start·total − 1
  EXPECT_NEAR(schedule.lr(299999), 3.5e-4 / 25 / 1e4, 1e-18);
}

TEST(OneCycle, RejectsBadOptionsAndSteps) {
  OneCycleOptions options;
  options.total_steps = 1000;
  EXPECT_THROW(OneCycleSchedule(options).lr(1001), fslam::Error);
  options.pct_start = 1.5;
  EXPECT_THROW(OneCycleSchedule{options}, fslam::Error);
  EXPECT_THROW(parse_anneal("cosine"), fslam::Error);
}

}  // namespace
}  // namespace fslam::train
