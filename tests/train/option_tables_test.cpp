// Every option table of the training run and the layers below it states the checks its struct does: a value just
// outside each stated bound is refused with the key named, one just inside is accepted (support/option_table_probes.h).
#include <gtest/gtest.h>

#include "fslam/ba/options_table.h"
#include "fslam/corr/options_table.h"
#include "fslam/data/options_table.h"
#include "fslam/io/runtime.h"
#include "fslam/net/options_table.h"
#include "fslam/train/options_table.h"
#include "option_table_probes.h"

namespace fslam::train {
namespace {

using fslam::testing::expect_constraints_enforced;

TEST(OptionTables, TheTrainingRunStatesEveryCheckOfItsKeys) {
  // The disagreements this replaced: --describe said train.gamma in [0, 1], train.restart_probability in [0, 1],
  // train.pct_start in [0, 1] and model.corr.levels >= 1, while the checks wanted (0, 1], [0, 1), (0, 1), [1, 16].
  const int probed = expect_constraints_enforced<TrainingRunOptions>(
      training_run_options_table(), [](const TrainingRunOptions& o) { o.check_values(); });
  EXPECT_GE(probed, 30);
}

TEST(OptionTables, EveryPartOfTheRunStatesItsChecks) {
  EXPECT_EQ(
      expect_constraints_enforced<TrainerOptions>(trainer_options_table(), [](const TrainerOptions& o) { o.check(); }),
      14);
  EXPECT_EQ(expect_constraints_enforced<OneCycleOptions>(one_cycle_options_table(),
                                                         [](const OneCycleOptions& o) { o.check(); }),
            5);
  EXPECT_EQ(expect_constraints_enforced<GradientScalerOptions>(gradient_scaler_options_table(),
                                                               [](const GradientScalerOptions& o) { o.check(); }),
            4);
  EXPECT_EQ(expect_constraints_enforced<net::HybridFlowNetOptions>(
                net::hybrid_flow_net_options_table(), [](const net::HybridFlowNetOptions& o) { o.check(); }),
            15);
  EXPECT_EQ(expect_constraints_enforced<corr::CorrOptions>(corr::corr_options_table(),
                                                           [](const corr::CorrOptions& o) { o.check(); }),
            2);
  EXPECT_EQ(expect_constraints_enforced<ba::ReliabilityOptions>(ba::reliability_options_table(),
                                                                [](const ba::ReliabilityOptions& o) { o.check(); }),
            2);
  EXPECT_EQ(
      expect_constraints_enforced<ba::BaOptions>(ba::ba_options_table(), [](const ba::BaOptions& o) { o.check(); }), 9);
  EXPECT_EQ(expect_constraints_enforced<data::ClipOptions>(data::clip_options_table(),
                                                           [](const data::ClipOptions& o) { o.check(); }),
            9);
  EXPECT_EQ(expect_constraints_enforced<data::TartanAirOptions>(data::tartanair_options_table(),
                                                                [](const data::TartanAirOptions& o) { o.check(); }),
            3);
  EXPECT_EQ(expect_constraints_enforced<data::LoaderOptions>(data::loader_options_table(),
                                                             [](const data::LoaderOptions& o) { o.check(); }),
            4);
  // The runtime section has no struct check: its table's is the one (io/runtime.cpp).
  EXPECT_EQ(expect_constraints_enforced<io::RuntimeOptions>(
                io::runtime_options_table(), [](const io::RuntimeOptions& o) { io::runtime_options_table().check(o); }),
            3);
}

TEST(OptionTables, ARenamedKeyIsNamedInTheRulesOfItsTable) {
  TrainingRunOptions o;
  o.trainer.schedule.pct_start = 0.5;
  o.trainer.schedule.total_steps = 2;
  try {
    training_run_options_table().check(o);
    FAIL() << "a warm-up of one step was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("train.pct_start * train.steps must exceed 1"), std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace fslam::train
