// The training step and exact resumption from a checkpoint, on a tiny synthetic batch.
#include "fslam/train/trainer.h"

#include <gtest/gtest.h>

#include <fstream>

#include "fslam/geom/se3.h"
#include "fslam/net/convex_upsample.h"
#include "fslam/util/check.h"
#include "test_support.h"
#include "trainer_test_support.h"

namespace fslam::train {
namespace {

constexpr int64_t kFrames = 3, kHeight = 64, kWidth = 64;

TrainBatch make_batch() {
  at::manual_seed(7);
  TrainBatch batch;
  batch.images = at::randint(0, 256, {1, kFrames, 3, kHeight, kWidth}, at::kByte);
  at::Tensor xi = at::zeros({1, kFrames, 6});
  xi.select(2, 0).copy_(0.03 * at::arange(kFrames, at::kFloat));
  xi.select(2, 4).copy_(0.01 * at::arange(kFrames, at::kFloat));
  batch.poses = geom::se3::exp(xi);
  batch.disps = 0.5 + 0.5 * at::rand({1, kFrames, kHeight, kWidth});
  batch.intrinsics = at::tensor({50.0f, 50.0f, 31.5f, 31.5f}).repeat({1, kFrames, 1});
  std::vector<int64_t> ii, jj;
  for (int64_t i = 0; i < kFrames; ++i) {
    for (int64_t j = 0; j < kFrames; ++j) {
      if (i != j && std::abs(i - j) <= 2) {
        ii.push_back(i);
        jj.push_back(j);
      }
    }
  }
  batch.ii = at::tensor(ii, at::kLong);
  batch.jj = at::tensor(jj, at::kLong);
  return batch;
}

using trainer_testing::parameters_of;
using trainer_testing::seeded_model;
using trainer_testing::small_trainer_options;

TEST(Trainer, StepUpdatesTheModelWithFiniteLossesAtTheScheduledRate) {
  Trainer trainer(seeded_model(1), small_trainer_options());
  const TrainBatch batch = make_batch();
  const std::vector<at::Tensor> before = parameters_of(trainer.model());
  const StepReport report = trainer.train_step(batch);
  EXPECT_FALSE(report.skipped);
  EXPECT_TRUE(std::isfinite(report.loss));
  EXPECT_GT(report.loss, 0.0);
  EXPECT_GE(report.runs, 1);
  EXPECT_DOUBLE_EQ(report.lr, OneCycleSchedule(small_trainer_options().schedule).lr(0));
  EXPECT_EQ(trainer.step(), 1);
  const std::vector<at::Tensor> after = parameters_of(trainer.model());
  int64_t changed = 0;
  for (size_t k = 0; k < before.size(); ++k) changed += at::equal(before[k], after[k]) ? 0 : 1;
  EXPECT_GT(changed, 0);
}

// train.optimizer = sgd: p ← p − lr·(g + wd·p) with g the clipped gradient (still in p.grad() after the step).
TEST(Trainer, PlainSgdStepsAgainstTheGradient) {
  TrainerOptions options = small_trainer_options();
  options.optimizer = OptimizerKind::kSgd;
  options.weight_decay = 0.1;
  Trainer trainer(seeded_model(1), options);
  const std::vector<at::Tensor> before = parameters_of(trainer.model());
  const StepReport report = trainer.train_step(make_batch());
  ASSERT_FALSE(report.skipped);
  const std::vector<at::Tensor> after = parameters_of(trainer.model());
  const std::vector<at::Tensor> parameters = trainer.model()->parameters();
  double largest_step = 0;
  for (size_t k = 0; k < parameters.size(); ++k) {
    const at::Tensor g = parameters[k].grad().defined() ? parameters[k].grad() : at::zeros_like(before[k]);
    const at::Tensor expected =
        parameters[k].requires_grad() ? before[k] - report.lr * (g + 0.1 * before[k]) : before[k];
    EXPECT_TRUE(at::allclose(after[k], expected, 0, 2e-7 * (1 + before[k].abs().max().item<double>()))) << k;
    largest_step = std::max(largest_step, (after[k] - before[k]).abs().max().item<double>());
  }
  EXPECT_GT(largest_step, 1e-8);
  EXPECT_EQ(parse_optimizer("sgd"), OptimizerKind::kSgd);
  EXPECT_EQ(parse_optimizer("adamw"), OptimizerKind::kAdamW);
  EXPECT_THROW(parse_optimizer("adam"), fslam::Error);
}

// A restart starts from the up-sampled disparity at [3::8, 3::8] (DROID-SLAM train.py), not from the 1/8-grid BA
// state. The mask makes up-sampled pixel (3, 3) of every cell take its bottom-right neighbour (3×3 neighbourhood
// index 8; zero padding past the border), so the restart's values are the grid's shifted by one row and column.
TEST(Trainer, RestartDisparityIsTheUpsampledDisparityAtRowsAndColumns3Mod8) {
  const at::Tensor coarse = at::arange(1, 10, at::kFloat).view({1, 1, 3, 3});
  at::Tensor mask = at::zeros({1, 1, 9, 8, 8, 3, 3});
  mask.select(2, 8).select(2, 3).select(2, 3).fill_(60.0);
  const at::Tensor up = net::upsample_disparity(coarse, mask.view({1, 1, 576, 3, 3}));
  const at::Tensor restart = restart_disparity(up.requires_grad_());
  const at::Tensor expected = at::tensor({5.0f, 6.0f, 0.0f, 8.0f, 9.0f, 0.0f, 0.0f, 0.0f, 0.0f}).view({1, 1, 3, 3});
  EXPECT_FALSE(restart.requires_grad());
  EXPECT_TRUE(at::allclose(restart, expected, 0, 1e-5)) << restart;
}

TEST(Trainer, ResumesExactlyFromACheckpoint) {
  const TrainBatch batch = make_batch();
  const auto dir = testing::make_temp_dir("trainer");
  // Uninterrupted: two steps.
  Trainer straight(seeded_model(2), small_trainer_options());
  const StepReport first_report = straight.train_step(batch);
  const StepReport second = straight.train_step(batch);
  EXPECT_GT(first_report.runs + second.runs, 2) << "no restart drawn: the test would not cover restarts";
  // Interrupted after one step, resumed into a differently initialised model.
  Trainer first(seeded_model(2), small_trainer_options());
  first.train_step(batch);
  first.save_checkpoint(dir / "ckpt.pt", "train:\n  note: test\n", 17);
  Trainer resumed(seeded_model(99), small_trainer_options());
  EXPECT_EQ(resumed.load_checkpoint(dir / "ckpt.pt"), 17);
  EXPECT_EQ(resumed.step(), 1);
  const StepReport resumed_second = resumed.train_step(batch);
  EXPECT_EQ(resumed_second.loss, second.loss);
  EXPECT_EQ(resumed_second.runs, second.runs);
  const std::vector<at::Tensor> a = parameters_of(straight.model()), b = parameters_of(resumed.model());
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(at::equal(a[k], b[k])) << "parameter " << k;
  EXPECT_EQ(read_checkpoint_config(dir / "ckpt.pt"), "train:\n  note: test\n");
}

// CUDA training (device machine only): the same seed gives the first step's loss of the CPU to float tolerance, a
// checkpoint written on CUDA resumes on the CPU (and the other way round) at the same step with the loss of the
// uninterrupted run.
TEST(TrainerCuda, MatchesTheCpuAndResumesAcrossDevices) {
  FSLAM_REQUIRE_CUDA();
  const TrainBatch batch = make_batch();
  const c10::Device cuda(c10::kCUDA, 0);
  Trainer cpu(seeded_model(5), small_trainer_options());
  net::HybridFlowNet cuda_model = seeded_model(5);
  cuda_model->to(cuda);
  Trainer gpu(cuda_model, small_trainer_options());
  const StepReport cpu_first = cpu.train_step(batch), gpu_first = gpu.train_step(batch);
  EXPECT_EQ(gpu_first.runs, cpu_first.runs);
  EXPECT_NEAR(gpu_first.loss, cpu_first.loss, 1e-3 * cpu_first.loss);
  const auto dir = testing::make_temp_dir("trainer_cuda");
  gpu.save_checkpoint(dir / "cuda.pt", "", 0);
  cpu.save_checkpoint(dir / "cpu.pt", "", 0);
  const StepReport gpu_second = gpu.train_step(batch), cpu_second = cpu.train_step(batch);
  Trainer on_cpu(seeded_model(6), small_trainer_options());
  on_cpu.load_checkpoint(dir / "cuda.pt");
  EXPECT_EQ(on_cpu.step(), 1);
  EXPECT_NEAR(on_cpu.train_step(batch).loss, gpu_second.loss, 1e-3 * gpu_second.loss);
  net::HybridFlowNet other = seeded_model(6);
  other->to(cuda);
  Trainer on_gpu(other, small_trainer_options());
  on_gpu.load_checkpoint(dir / "cpu.pt");
  EXPECT_EQ(on_gpu.step(), 1);
  EXPECT_NEAR(on_gpu.train_step(batch).loss, cpu_second.loss, 1e-3 * cpu_second.loss);
}

// Mixed precision (device machine only): a bf16 and an fp16 step give the float32 step's loss to the precision of
// their 8 and 11 mantissa bits (the first iteration's inputs are the same; the losses are float32 sums over
// network outputs with relative errors of order 2^-8 and 2^-11), finite gradients, and an fp16 checkpoint keeps
// the loss scale.
TEST(TrainerCuda, MixedPrecisionStepsTrackFloat32AndCheckpointTheLossScale) {
  FSLAM_REQUIRE_CUDA();
  const TrainBatch batch = make_batch();
  const c10::Device cuda(c10::kCUDA, 0);
  TrainerOptions options = small_trainer_options();
  options.restart_probability = 0.0;
  auto first_loss = [&](MixedPrecision amp) {
    net::HybridFlowNet model = seeded_model(5);
    model->to(cuda);
    TrainerOptions o = options;
    o.amp = amp;
    Trainer trainer(model, o);
    const StepReport report = trainer.train_step(batch);
    EXPECT_FALSE(report.skipped) << mixed_precision_name(amp);
    return report.loss;
  };
  const double reference = first_loss(MixedPrecision::kNone);
  EXPECT_NEAR(first_loss(MixedPrecision::kBf16), reference, 0.05 * reference);
  EXPECT_NEAR(first_loss(MixedPrecision::kFp16), reference, 0.01 * reference);

  options.amp = MixedPrecision::kFp16;
  net::HybridFlowNet model = seeded_model(5);
  model->to(cuda);
  Trainer trainer(model, options);
  trainer.train_step(batch);
  const auto dir = testing::make_temp_dir("trainer_amp");
  trainer.save_checkpoint(dir / "fp16.pt", "", 0);
  const StepReport continued = trainer.train_step(batch);
  net::HybridFlowNet other = seeded_model(6);
  other->to(cuda);
  Trainer resumed(other, options);
  resumed.load_checkpoint(dir / "fp16.pt");
  EXPECT_NEAR(resumed.train_step(batch).loss, continued.loss, 1e-5 * continued.loss);
}

TEST(Trainer, MixedPrecisionOnTheCpuIsRefusedNamingTheKey) {
  for (const MixedPrecision amp : {MixedPrecision::kBf16, MixedPrecision::kFp16}) {
    TrainerOptions options = small_trainer_options();
    options.amp = amp;
    try {
      Trainer trainer(seeded_model(4), options);
      ADD_FAILURE() << "train.amp " << mixed_precision_name(amp) << " accepted on the CPU";
    } catch (const fslam::Error& error) {
      EXPECT_NE(std::string(error.what()).find("train.amp"), std::string::npos) << error.what();
    }
  }
  EXPECT_EQ(parse_mixed_precision("bf16"), MixedPrecision::kBf16);
  EXPECT_EQ(parse_mixed_precision("fp16"), MixedPrecision::kFp16);
  EXPECT_EQ(parse_mixed_precision("none"), MixedPrecision::kNone);
  try {
    parse_mixed_precision("fp8");
    ADD_FAILURE() << "fp8 parsed";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find("train.amp"), std::string::npos) << error.what();
  }
}

TEST(Trainer, BadCheckpointsAreNamed) {
  const auto dir = testing::make_temp_dir("trainer");
  Trainer trainer(seeded_model(3), small_trainer_options());
  auto message_of = [&](const std::filesystem::path& path) {
    try {
      trainer.load_checkpoint(path);
    } catch (const fslam::Error& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  EXPECT_NE(message_of(dir / "missing.pt").find("missing.pt"), std::string::npos);
  std::ofstream(dir / "garbage.pt") << "not a checkpoint";
  EXPECT_NE(message_of(dir / "garbage.pt").find("garbage.pt"), std::string::npos);
  // A truncated real checkpoint.
  trainer.save_checkpoint(dir / "full.pt", "", 0);
  const auto size = std::filesystem::file_size(dir / "full.pt");
  std::filesystem::copy_file(dir / "full.pt", dir / "cut.pt");
  std::filesystem::resize_file(dir / "cut.pt", size / 2);
  EXPECT_NE(message_of(dir / "cut.pt").find("cut.pt"), std::string::npos);
  // AdamW's state into an SGD run.
  TrainerOptions sgd = small_trainer_options();
  sgd.optimizer = OptimizerKind::kSgd;
  Trainer sgd_trainer(seeded_model(3), sgd);
  try {
    sgd_trainer.load_checkpoint(dir / "full.pt");
    ADD_FAILURE() << "an AdamW checkpoint loaded into an SGD trainer";
  } catch (const fslam::Error& error) {
    EXPECT_NE(std::string(error.what()).find("train.optimizer"), std::string::npos) << error.what();
  }
}

TEST(Trainer, RejectsBadOptionsAndBatches) {
  TrainerOptions options = small_trainer_options();
  options.restart_probability = 1.0;
  EXPECT_THROW(Trainer(seeded_model(4), options), fslam::Error);
  Trainer trainer(seeded_model(4), small_trainer_options());
  TrainBatch batch = make_batch();
  batch.disps = batch.disps.narrow(2, 0, 16);
  EXPECT_THROW(trainer.train_step(batch), fslam::Error);
}

}  // namespace
}  // namespace fslam::train
