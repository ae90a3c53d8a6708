// A training run's folder (train/training_folder.h): the logs' writer against their reader, the checkpoint names.
#include "fslam/train/training_folder.h"

#include <gtest/gtest.h>

#include <fstream>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::train {
namespace {

namespace fs = std::filesystem;

TEST(TrainingFolder, LogsAreReadBackByColumnName) {
  const TrainingFolder folder(testing::make_temp_dir("training_folder"));
  StepReport report;
  report.step = 10;
  report.loss = 1.25;
  report.rotation_error_deg = 1.0 / 3.0;
  report.flow_epe = 2.5;
  report.runs = 2;
  append_training_log(folder.log(), report, 0.5);
  report.step = 20;
  report.skipped = true;
  append_training_log(folder.log(), report, 0.25);
  const auto columns = read_log_columns(folder.log());  // one header, two rows
  EXPECT_EQ(columns.at(log_column::kStep), (std::vector<double>{10, 20}));
  EXPECT_EQ(columns.at(log_column::kLoss), (std::vector<double>{1.25, 1.25}));
  EXPECT_NEAR(columns.at(log_column::kRotationError)[0], 1.0 / 3.0, 1e-9);  // 9 significant digits
  EXPECT_EQ(columns.at(log_column::kFlowEpe)[1], 2.5);
  EXPECT_EQ(columns.at("skipped"), (std::vector<double>{0, 1}));
  EXPECT_EQ(columns.at("steps_per_second"), (std::vector<double>{0.5, 0.25}));
  EXPECT_EQ(columns.at("target_loss"), (std::vector<double>{0.0, 0.0}));
  EXPECT_EQ(columns.size(), 13u);

  ValidationReport validation;
  validation.clips = 8;
  validation.translation_error = 0.125;
  append_validation_log(folder.validation_log(), 100, validation);
  const auto rows = read_log_columns(folder.validation_log());
  EXPECT_EQ(rows.at(log_column::kStep), (std::vector<double>{100}));
  EXPECT_EQ(rows.at(log_column::kTranslationError), (std::vector<double>{0.125}));
  EXPECT_EQ(rows.at("clips"), (std::vector<double>{8}));
}

TEST(TrainingFolder, BadLogsNameFileAndLine) {
  const fs::path dir = testing::make_temp_dir("training_folder");
  auto error_of = [&](const std::string& text) {
    std::ofstream(dir / "log.csv") << text;
    return testing::error_of([&] { read_log_columns(dir / "log.csv"); });
  };
  EXPECT_NE(error_of("step,loss\n1,2\n3\n").find("line 3 has fewer than 2 fields"), std::string::npos);
  EXPECT_NE(error_of("step,loss\n1,x\n").find("line 2: 'x' is not a number"), std::string::npos);
  EXPECT_NE(error_of("").find("is empty"), std::string::npos);
  EXPECT_NE(testing::error_of([&] { read_log_columns(dir / "none.csv"); }).find("cannot read"), std::string::npos);
}

TEST(TrainingFolder, TheNewestCheckpointIsTheHighestStep) {
  const TrainingFolder folder(testing::make_temp_dir("training_folder"));
  EXPECT_TRUE(folder.latest_checkpoint().empty());  // no checkpoints/ yet
  EXPECT_EQ(folder.checkpoint(1500).filename(), "step_00001500.pt");
  fs::create_directories(folder.checkpoints());
  for (int64_t step : {50, 1500, 200}) std::ofstream(folder.checkpoint(step)) << "x";
  std::ofstream(folder.checkpoints() / "step_99999999.pt.tmp") << "x";  // not a checkpoint
  EXPECT_EQ(folder.latest_checkpoint(), folder.checkpoint(1500));
}

}  // namespace
}  // namespace fslam::train
