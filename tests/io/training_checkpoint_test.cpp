#include "fslam/io/training_checkpoint.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/serialize/output-archive.h>

#include <fstream>
#include <functional>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::io {
namespace {

using testing::error_of;

TEST(TrainingCheckpoint, EveryEntryIsReadBackAsWritten) {
  const auto dir = testing::make_temp_dir("training_checkpoint");
  TrainingCheckpointHeader header;
  header.step = 1200;
  header.skipped_steps = 3;
  header.loader_position = 9600;
  header.config_yaml = "train:\n  steps: 2000\n";
  header.prior = "foundation_stereo";
  header.optimizer_kind = "sgd";
  header.amp_scale = 32768.0;
  header.amp_growth_tracker = 17;
  torch::serialize::OutputArchive model, optimizer;
  model.write("weight", at::arange(6, at::kFloat));
  optimizer.write("momentum", at::ones({2}));
  write_training_checkpoint(dir / "step_001200.pt", header, model, optimizer);

  TrainingCheckpoint read = read_training_checkpoint(dir / "step_001200.pt", c10::kCPU);
  EXPECT_EQ(read.header.step, 1200);
  EXPECT_EQ(read.header.skipped_steps, 3);
  EXPECT_EQ(read.header.loader_position, 9600);
  EXPECT_EQ(read.header.config_yaml, header.config_yaml);
  EXPECT_EQ(read.header.prior, "foundation_stereo");
  EXPECT_EQ(read.header.optimizer_kind, std::optional<std::string>("sgd"));
  EXPECT_EQ(read.header.amp_scale, std::optional<double>(32768.0));
  EXPECT_EQ(read.header.amp_growth_tracker, std::optional<int64_t>(17));
  at::Tensor weight, momentum;
  read.model.read("weight", weight);
  read.optimizer.read("momentum", momentum);
  EXPECT_TRUE(weight.equal(at::arange(6, at::kFloat)));
  EXPECT_TRUE(momentum.equal(at::ones({2})));

  // Entries that earlier checkpoints lack stay empty.
  header.optimizer_kind.reset();
  header.amp_scale.reset();
  write_training_checkpoint(dir / "old.pt", header, model, optimizer);
  const TrainingCheckpoint old = read_training_checkpoint(dir / "old.pt", c10::kCPU);
  EXPECT_FALSE(old.header.optimizer_kind.has_value());
  EXPECT_FALSE(old.header.amp_scale.has_value());
}

TEST(TrainingCheckpoint, ForeignAndBrokenFilesAreErrorsNamingTheFile) {
  const auto dir = testing::make_temp_dir("training_checkpoint_bad");
  EXPECT_NE(error_of([&] { read_training_checkpoint(dir / "absent.pt", c10::kCPU); }).find("absent.pt"),
            std::string::npos);
  torch::serialize::OutputArchive other;
  other.write("format_version", c10::IValue(int64_t{2}));
  other.save_to((dir / "v2.pt").string());
  const std::string v2 = error_of([&] { read_training_checkpoint(dir / "v2.pt", c10::kCPU); });
  EXPECT_NE(v2.find("v2.pt"), std::string::npos) << v2;
  EXPECT_NE(v2.find("format version 2"), std::string::npos) << v2;
  torch::serialize::OutputArchive headerless;
  headerless.write("format_version", c10::IValue(kTrainingCheckpointVersion));
  headerless.write("step", c10::IValue(int64_t{5}));
  headerless.save_to((dir / "partial.pt").string());
  const std::string partial = error_of([&] { read_training_checkpoint(dir / "partial.pt", c10::kCPU); });
  EXPECT_NE(partial.find("'skipped_steps'"), std::string::npos) << partial;
  std::ofstream(dir / "garbage.pt") << "not a checkpoint";
  EXPECT_NE(error_of([&] { read_training_checkpoint(dir / "garbage.pt", c10::kCPU); }).find("garbage.pt"),
            std::string::npos);
}

}  // namespace
}  // namespace fslam::io
