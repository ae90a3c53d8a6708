// A whole (tiny) training run on `fslam synth` data: interruption, checkpoint, resumption, log and config files.
#include "fslam/train/training_run.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "fslam/data/synth.h"
#include "fslam/train/training_folder.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::train {
namespace {

// 16-frame rendered rooms at 128×96.
data::SynthOptions small_rooms(uint64_t seed) {
  data::SynthOptions synth;
  synth.width = 128;
  synth.height = 96;
  synth.intrinsics = {64.0, 64.0, 64.0, 48.0};
  synth.frames = 16;
  synth.seed = seed;
  return synth;
}

TrainingRunOptions tiny_run(const std::filesystem::path& dir) {
  if (!std::filesystem::exists(dir / "data")) data::write_synth_dataset(dir / "data", small_rooms(5), 1);
  TrainingRunOptions options;
  options.data_root = dir / "data";
  options.output_dir = dir / "run";
  options.checkpoint_every = 100;
  options.log_every = 1;
  options.config_yaml = "train:\n  note: tiny\n";
  options.trainer.iterations = 1;
  options.trainer.restart_probability = 0.0;
  options.trainer.schedule.total_steps = 3;
  options.trainer.schedule.pct_start = 0.5;
  options.clip.frames = 3;
  options.clip.height = 64;
  options.clip.width = 64;
  options.clip.min_flow = 0.5;
  options.clip.max_flow = 40.0;
  options.loader.workers = 1;
  return options;
}

// Two rendered scenes, the second held out for validation.
void hold_out_a_validation_scene(TrainingRunOptions& options, const std::filesystem::path& dir) {
  data::write_synth_dataset(dir / "validation_data", small_rooms(6), 2);
  options.data_root = dir / "validation_data";
  options.dataset.validation = {"synth_001"};
}

int64_t count_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  int64_t lines = 0;
  std::string line;
  while (std::getline(in, line)) ++lines;
  return lines;
}

TEST(TrainingRun, InterruptCheckpointAndResume) {
  const auto dir = testing::make_temp_dir("training_run");
  TrainingRunOptions options = tiny_run(dir);
  std::atomic<bool> stop{false};
  // Stop after the second step, as a SIGINT handler would.
  const TrainingRunSummary first = run_training(
      options, [&](const TrainingProgress& progress) { stop = progress.report.step >= 2; }, &stop);
  EXPECT_TRUE(first.interrupted);
  EXPECT_EQ(first.end_step, 2);
  EXPECT_EQ(first.last_checkpoint.filename(), "step_00000002.pt");
  EXPECT_EQ(TrainingFolder(options.output_dir).latest_checkpoint(), first.last_checkpoint);

  options.resume = true;
  const TrainingRunSummary second = run_training(options);
  EXPECT_FALSE(second.interrupted);
  EXPECT_EQ(second.start_step, 2);
  EXPECT_EQ(second.end_step, 3);
  EXPECT_TRUE(std::filesystem::exists(options.output_dir / "checkpoints" / "step_00000003.pt"));
  EXPECT_EQ(count_lines(options.output_dir / "log.csv"), 1 + 3);  // header + one row per step
  // Every logged step trained on a clip: a positive loss and one run (no restarts configured).
  std::ifstream log(options.output_dir / "log.csv");
  std::string row;
  std::getline(log, row);
  while (std::getline(log, row)) {
    std::stringstream fields(row);
    std::string step, loss;
    std::getline(fields, step, ',');
    std::getline(fields, loss, ',');
    EXPECT_GT(std::stod(loss), 0.0) << row;
  }
  EXPECT_EQ(read_checkpoint_config(second.last_checkpoint), options.config_yaml);
  std::ifstream config(options.output_dir / "config.yaml");
  EXPECT_TRUE(config.good());
}

TEST(TrainingRun, StopsAfterTooManyNonFiniteStepsInARow) {
  const auto dir = testing::make_temp_dir("training_run");
  TrainingRunOptions options = tiny_run(dir);
  // From step 2 on, one ground-truth inverse depth is NaN (the loader would have zeroed it): the flow loss is NaN
  // while the network's inputs stay finite. (An exploding learning rate is no test of this: the BA rejects the
  // non-finite confidences it then gets with an error, before any loss.)
  int64_t batches = 0;
  options.batch_hook = [&](TrainBatch& batch) {
    if (++batches >= 2) batch.disps[0][1][5][5] = std::numeric_limits<float>::quiet_NaN();
  };
  options.trainer.schedule.total_steps = 10;
  options.max_skipped_in_row = 3;
  std::string message;
  try {
    run_training(options);
  } catch (const fslam::Error& error) {
    message = error.what();
  }
  EXPECT_NE(message.find("3 steps in a row were skipped at step 4"), std::string::npos) << message;
  EXPECT_NE(message.find("max_skipped_in_row"), std::string::npos) << message;
  // The log counts them: step 1 trained, steps 2–4 skipped.
  EXPECT_EQ(read_log_columns(options.output_dir / "log.csv").at("skipped"), (std::vector<double>{0, 1, 1, 1}));
}

TEST(TrainingRun, ValidatesOnTheValidationSequencesAtStartAndPeriodically) {
  const auto dir = testing::make_temp_dir("training_run");
  TrainingRunOptions options = tiny_run(dir);
  hold_out_a_validation_scene(options, dir);
  options.validate_every = 2;
  options.validation_clips = 2;
  std::vector<std::pair<int64_t, ValidationReport>> seen;
  run_training(options, {}, nullptr, [&](int64_t step, const ValidationReport& v) { seen.emplace_back(step, v); });
  ASSERT_EQ(seen.size(), 3u);  // steps 0, 2 and the last one (3)
  EXPECT_EQ(seen[0].first, 0);
  EXPECT_EQ(seen[1].first, 2);
  EXPECT_EQ(seen[2].first, 3);
  for (const auto& [step, v] : seen) {
    EXPECT_EQ(v.clips, 2);
    EXPECT_TRUE(std::isfinite(v.rotation_error_deg) && v.rotation_error_deg >= 0) << step;
    EXPECT_TRUE(std::isfinite(v.flow_epe) && v.flow_epe > 0) << step;
  }
  EXPECT_EQ(count_lines(options.output_dir / "validation.csv"), 1 + 3);
}

// Fine-tuning: a fresh run from another run's weights starts where that run ended (the same validation at step 0 as
// the first run's last one, bit for bit: same clips, same weights), with a fresh step count and schedule.
TEST(TrainingRun, StartsAFreshRunFromInitialWeights) {
  const auto dir = testing::make_temp_dir("training_run");
  TrainingRunOptions options = tiny_run(dir);
  hold_out_a_validation_scene(options, dir);
  options.validate_every = 3;
  options.validation_clips = 1;
  std::vector<ValidationReport> first;
  const TrainingRunSummary trained =
      run_training(options, {}, nullptr, [&](int64_t, const ValidationReport& v) { first.push_back(v); });
  ASSERT_EQ(first.size(), 2u);  // steps 0 and 3
  ASSERT_NE(first[0].flow_epe, first[1].flow_epe);

  options.output_dir = dir / "fine_tuned";
  options.initial_weights = trained.last_checkpoint;
  std::vector<ValidationReport> second;
  const TrainingRunSummary tuned =
      run_training(options, {}, nullptr, [&](int64_t, const ValidationReport& v) { second.push_back(v); });
  EXPECT_EQ(tuned.start_step, 0);
  EXPECT_EQ(tuned.end_step, 3);
  ASSERT_EQ(second.size(), 2u);
  EXPECT_EQ(second[0].flow_epe, first[1].flow_epe);
  EXPECT_EQ(second[0].rotation_error_deg, first[1].rotation_error_deg);

  // Weights of another network (a correlation radius that changes the motion encoder's input) name the key.
  options.output_dir = dir / "mismatched";
  options.model.corr.radius = 2;
  try {
    run_training(options);
    FAIL() << "weights of another network were accepted";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find(trained.last_checkpoint.string()), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("has shape"), std::string::npos) << error.what();
  }
  options.initial_weights = dir / "missing.fslam";
  EXPECT_THROW(run_training(options), fslam::Error);
}

TEST(TrainingRun, ResumeWithoutACheckpointAndMissingDataAreErrors) {
  const auto dir = testing::make_temp_dir("training_run");
  TrainingRunOptions options = tiny_run(dir);
  options.resume = true;
  EXPECT_THROW(run_training(options), fslam::Error);
  options.resume = false;
  options.data_root = dir / "nothing_here";
  EXPECT_THROW(run_training(options), fslam::Error);
}

}  // namespace
}  // namespace fslam::train
