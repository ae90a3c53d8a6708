// Data-parallel training over Gloo: two ranks (this test binary and a copy of it started as rank 1, meeting through
// a FileStore) with one clip each against their one-process equivalents: for train.ddp_gradients = global_batch one
// process that trains on both clips as a batch, for per_rank the mean of the two clips' separate gradients. What the
// mathematics fixes is asserted: the step-0 gradients (summed over the ranks, clipped) equal the batch's up to float32
// summation-order rounding, one plain SGD step (linear in the gradient) moves the weights alike up to lr times that
// rounding, both ranks hold identical bits, and a non-finite loss on one rank skips the step on both. AdamW's
// agreement over a few steps is reported, not asserted: its first updates are ±lr whatever the gradient's size, so
// the rounding of near-zero gradient entries decides their sign and the difference depends on the CPU's summation
// order (it exceeded any fixed limit on an Intel Xeon).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <torch/serialize.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <iostream>

#include "fslam/geom/se3.h"
#include "fslam/train/distributed.h"
#include "fslam/train/trainer.h"
#include "fslam/train/worker_launcher.h"
#include "test_support.h"
#include "trainer_test_support.h"

extern char** environ;

namespace fslam::train {
namespace {

constexpr const char* kWorkerDirVariable = "FSLAM_DATA_PARALLEL_TEST_DIR";
constexpr int64_t kFrames = 3, kHeight = 64, kWidth = 64, kSteps = 3;
constexpr int64_t kNonFiniteStep = 1;  // rank 1's clip has a NaN ground-truth depth at this step

// Clip `index` of a tiny synthetic sequence (deterministic in index); optionally with a NaN ground-truth inverse
// depth, which makes the flow loss NaN (the network's inputs stay finite).
TrainBatch make_clip(int64_t index, bool non_finite = false) {
  at::manual_seed(100 + index);
  TrainBatch batch;
  batch.images = at::randint(0, 256, {1, kFrames, 3, kHeight, kWidth}, at::kByte);
  at::Tensor xi = at::zeros({1, kFrames, 6});
  xi.select(2, 0).copy_((0.02 + 0.01 * index) * at::arange(kFrames, at::kFloat));
  xi.select(2, 4).copy_(0.01 * at::arange(kFrames, at::kFloat));
  batch.poses = geom::se3::exp(xi);
  batch.disps = 0.5 + 0.5 * at::rand({1, kFrames, kHeight, kWidth});
  batch.intrinsics = at::tensor({50.0f, 50.0f, 31.5f, 31.5f}).repeat({1, kFrames, 1});
  if (non_finite) batch.disps[0][1][10][10] = std::numeric_limits<float>::quiet_NaN();
  std::tie(batch.ii, batch.jj) = std::pair<at::Tensor, at::Tensor>(at::tensor({0, 1, 1, 2, 0, 2}, at::kLong),
                                                                   at::tensor({1, 0, 2, 1, 2, 0}, at::kLong));
  return batch;
}

TrainBatch both_clips(const TrainBatch& a, const TrainBatch& b) {
  TrainBatch batch = a;
  batch.images = at::cat({a.images, b.images});
  batch.poses = at::cat({a.poses, b.poses});
  batch.disps = at::cat({a.disps, b.disps});
  batch.intrinsics = at::cat({a.intrinsics, b.intrinsics});
  return batch;
}

using trainer_testing::parameters_of;
using trainer_testing::seeded_model;
using trainer_testing::small_trainer_options;

struct RankResult {
  std::vector<at::Tensor> per_rank_gradients;  // per_rank, step 0, unclipped: averaged over the ranks
  std::vector<at::Tensor> sgd_parameters;      // global_batch: after one plain SGD step
  std::vector<at::Tensor> first_gradients;     // of that step: summed over the ranks and clipped
  StepReport sgd_report;
  std::vector<at::Tensor> parameters;  // after kSteps AdamW steps
  std::vector<StepReport> reports;
};

// global_batch (the one-process batch is its equivalent) unless the test asks for per_rank.
TrainerOptions global_batch_options() {
  TrainerOptions options = small_trainer_options();
  options.ddp_gradients = DdpGradients::kGlobalBatch;
  return options;
}

// One SGD step of lr(0) = 0.01 (moves a weight by up to 0.01·2.5, far above the rounding checked below).
TrainerOptions sgd_trainer_options() {
  TrainerOptions options = global_batch_options();
  options.optimizer = OptimizerKind::kSgd;
  options.schedule.max_lr = 0.01 * options.schedule.div_factor;
  return options;
}

// per_rank without clipping, so that the averaged gradient can be compared with the mean of per-clip gradients
// (clipping scales by the norm of the whole average).
TrainerOptions per_rank_options() {
  TrainerOptions options = sgd_trainer_options();
  options.ddp_gradients = DdpGradients::kPerRank;
  options.clip_norm = 1e30;
  return options;
}

// The relative rounding difference of two float32 summation orders of n terms grows like u·√n (u = 2⁻²⁴, rounding
// errors adding as a random walk); 8 covers its spread. n: the terms summed into one weight's gradient or the loss,
// every full-resolution pixel of every frame of the batch, for every update iteration of every run.
double summation_tolerance(const StepReport& report) {
  const double iterations = static_cast<double>(small_trainer_options().iterations);
  const double n = 2.0 /* clips */ * kFrames * kHeight * kWidth * iterations * static_cast<double>(report.runs);
  return 8.0 * std::ldexp(1.0, -24) * std::sqrt(n);
}

double max_abs(const std::vector<at::Tensor>& tensors) {
  double m = 0;
  for (const at::Tensor& t : tensors) m = std::max(m, t.abs().max().item<double>());
  return m;
}

double max_abs_difference(const std::vector<at::Tensor>& a, const std::vector<at::Tensor>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) m = std::max(m, (a[k] - b[k]).abs().max().item<double>());
  return m;
}

std::vector<at::Tensor> gradients_of(net::HybridFlowNet& model) {
  std::vector<at::Tensor> out;
  for (const at::Tensor& p : model->parameters()) {
    out.push_back(p.grad().defined() ? p.grad().detach().clone() : at::zeros_like(p));
  }
  return out;
}

// Rank `rank` of 2 on its own clip (rank r reads clip r), from models initialised differently on each rank (the
// broadcast must make them equal): one per_rank SGD step, one global_batch SGD step, then kSteps AdamW steps.
RankResult run_rank(const std::filesystem::path& dir, int64_t rank) {
  auto parallel =
      std::make_shared<DataParallel>(dir / "store", rank, 2, c10::Device(c10::kCPU), std::chrono::seconds(120));
  EXPECT_EQ(parallel->backend_name(), "gloo");
  RankResult result;
  Trainer per_rank(seeded_model(rank == 0 ? 1 : 99), per_rank_options(), parallel);
  per_rank.train_step(make_clip(rank));
  result.per_rank_gradients = gradients_of(per_rank.model());
  Trainer sgd(seeded_model(rank == 0 ? 1 : 99), sgd_trainer_options(), parallel);
  result.sgd_report = sgd.train_step(make_clip(rank));
  result.first_gradients = gradients_of(sgd.model());
  result.sgd_parameters = parameters_of(sgd.model());
  Trainer trainer(seeded_model(rank == 0 ? 1 : 99), global_batch_options(), parallel);
  for (int64_t step = 0; step < kSteps; ++step) {
    result.reports.push_back(trainer.train_step(make_clip(rank, rank == 1 && step == kNonFiniteStep)));
  }
  result.parameters = parameters_of(trainer.model());
  return result;
}

// Rank 1, run in a process started by the test below (skipped when run on its own).
TEST(DataParallelWorker, RankOne) {
  const char* dir = std::getenv(kWorkerDirVariable);
  if (dir == nullptr) GTEST_SKIP() << "rank 1 of DataParallel.TwoGlooRanksMatchOneProcessWithBothClipsAsABatch";
  RankResult result = run_rank(dir, 1);
  torch::save(result.parameters, (std::filesystem::path(dir) / "rank1.pt").string());
  torch::save(result.sgd_parameters, (std::filesystem::path(dir) / "rank1_sgd.pt").string());
}

pid_t start_rank_one(const std::filesystem::path& dir) {
  std::vector<std::string> env_strings = {std::string(kWorkerDirVariable) + "=" + dir.string()};
  for (char** e = environ; *e != nullptr; ++e) env_strings.emplace_back(*e);
  std::vector<char*> envp;
  for (std::string& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string program = own_command_line().front(), filter = "--gtest_filter=DataParallelWorker.RankOne";
  char* argv[] = {program.data(), filter.data(), nullptr};
  const pid_t pid = fork();
  if (pid == 0) {
    execve("/proc/self/exe", argv, envp.data());
    _exit(127);
  }
  return pid;
}

TEST(DataParallel, TwoGlooRanksMatchOneProcessWithBothClipsAsABatch) {
  const auto dir = testing::make_temp_dir("data_parallel");
  const pid_t rank_one = start_rank_one(dir);
  ASSERT_GT(rank_one, 0);
  const RankResult rank0 = run_rank(dir, 0);
  int status = 0;
  ASSERT_EQ(waitpid(rank_one, &status, 0), rank_one);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "rank 1 failed, status " << status;
  std::vector<at::Tensor> rank1_parameters, rank1_sgd_parameters;
  torch::load(rank1_parameters, (dir / "rank1.pt").string());
  torch::load(rank1_sgd_parameters, (dir / "rank1_sgd.pt").string());

  // The reference: one process, both clips as one batch (the batch with the NaN clip is skipped as a whole).
  Trainer single_sgd(seeded_model(1), sgd_trainer_options());
  const std::vector<at::Tensor> initial = parameters_of(single_sgd.model());
  const StepReport reference_sgd = single_sgd.train_step(both_clips(make_clip(0), make_clip(1)));
  const std::vector<at::Tensor> reference_gradients = gradients_of(single_sgd.model());
  const std::vector<at::Tensor> reference_sgd_parameters = parameters_of(single_sgd.model());

  // Step 0: gradients and loss to summation rounding.
  ASSERT_FALSE(rank0.sgd_report.skipped);
  ASSERT_EQ(rank0.sgd_report.runs, reference_sgd.runs);
  const double tolerance = summation_tolerance(reference_sgd);
  const double gradient_scale = max_abs(reference_gradients);
  const double gradient_difference = max_abs_difference(rank0.first_gradients, reference_gradients);
  std::cout << "step-0 gradients: largest difference " << gradient_difference << ", largest entry " << gradient_scale
            << ", tolerance " << tolerance * gradient_scale << "\n";
  EXPECT_GT(gradient_scale, 0.0);
  EXPECT_LE(gradient_difference, tolerance * gradient_scale);
  EXPECT_NEAR(rank0.sgd_report.loss, reference_sgd.loss, tolerance * reference_sgd.loss);

  // One SGD step: Δp = −lr·(g + wd·p), so the weights differ by lr times the gradient difference, plus the rounding
  // of the update (one float32 ulp of each side's weight).
  const double lr = reference_sgd.lr;
  const double sgd_limit = lr * tolerance * gradient_scale + 2.0 * std::ldexp(1.0, -23) * max_abs(initial);
  const double sgd_difference = max_abs_difference(rank0.sgd_parameters, reference_sgd_parameters);
  const double sgd_change = max_abs_difference(reference_sgd_parameters, initial);
  std::cout << "SGD step (lr " << lr << "): largest change " << sgd_change << ", largest difference " << sgd_difference
            << ", limit " << sgd_limit << "\n";
  EXPECT_GT(sgd_change, 100.0 * sgd_limit);  // the step is far above the rounding it is checked to
  EXPECT_LE(sgd_difference, sgd_limit);
  // Both ranks applied the same summed gradient to the same broadcast weights: identical bits.
  EXPECT_EQ(max_abs_difference(rank0.sgd_parameters, rank1_sgd_parameters), 0.0);

  // per_rank: the mean of the two clips' own (unscaled, unclipped) gradients, to the same summation bound.
  std::vector<at::Tensor> per_clip_mean;
  for (int64_t clip = 0; clip < 2; ++clip) {
    Trainer alone(seeded_model(1), per_rank_options());
    alone.train_step(make_clip(clip));
    const std::vector<at::Tensor> g = gradients_of(alone.model());
    if (per_clip_mean.empty()) {
      for (const at::Tensor& t : g) per_clip_mean.push_back(t / 2.0);
    } else {
      for (size_t k = 0; k < g.size(); ++k) per_clip_mean[k] += g[k] / 2.0;
    }
  }
  const double per_rank_scale = max_abs(per_clip_mean);
  const double per_rank_difference = max_abs_difference(rank0.per_rank_gradients, per_clip_mean);
  std::cout << "per_rank step-0 gradients: largest difference " << per_rank_difference << ", largest entry "
            << per_rank_scale << "\n";
  EXPECT_GT(per_rank_scale, 0.0);
  EXPECT_LE(per_rank_difference, tolerance * per_rank_scale);

  // AdamW, kSteps steps: the skip decisions and restart draws agree, step 0's loss to rounding, the ranks' weights
  // bit for bit; the agreement with the single process is reported.
  Trainer single(seeded_model(1), global_batch_options());
  std::vector<StepReport> reference;
  for (int64_t step = 0; step < kSteps; ++step) {
    reference.push_back(single.train_step(both_clips(make_clip(0), make_clip(1, step == kNonFiniteStep))));
  }
  for (int64_t step = 0; step < kSteps; ++step) {
    EXPECT_EQ(rank0.reports[step].skipped, step == kNonFiniteStep) << "step " << step;
    EXPECT_EQ(reference[step].skipped, step == kNonFiniteStep) << "step " << step;
    EXPECT_EQ(rank0.reports[step].runs, reference[step].runs) << "step " << step;
    std::cout << "AdamW step " << step << ": loss " << rank0.reports[step].loss << " (2 ranks) vs "
              << reference[step].loss << " (one process)\n";
  }
  EXPECT_NEAR(rank0.reports[0].loss, reference[0].loss, tolerance * reference[0].loss);
  const std::vector<at::Tensor> expected = parameters_of(single.model());
  ASSERT_EQ(rank0.parameters.size(), expected.size());
  ASSERT_EQ(rank1_parameters.size(), expected.size());
  EXPECT_EQ(max_abs_difference(rank0.parameters, rank1_parameters), 0.0);
  double sum_difference = 0, count = 0, above = 0;
  for (size_t k = 0; k < expected.size(); ++k) {
    const at::Tensor d = (rank0.parameters[k] - expected[k]).abs();
    sum_difference += d.sum().item<double>();
    count += static_cast<double>(d.numel());
    above += (d > 1e-7).sum().item<double>();
  }
  const double adamw_difference = max_abs_difference(rank0.parameters, expected);
  const double adamw_change = max_abs_difference(expected, initial);
  std::cout << "AdamW after " << kSteps << " steps (reported, not asserted): " << 100.0 * above / count
            << " % of the weights differ by > 1e-7, mean difference " << sum_difference / count << ", largest "
            << adamw_difference << " against a largest change of " << adamw_change << "\n";
  ::testing::Test::RecordProperty("adamw_weights_above_1e-7_percent", std::to_string(100.0 * above / count));
  ::testing::Test::RecordProperty("adamw_largest_difference", std::to_string(adamw_difference));
}

}  // namespace
}  // namespace fslam::train
