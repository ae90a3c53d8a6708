// One training step of the Hybrid Flow Network + BA on a batch of clips (DROID-SLAM's recipe, DESIGN.md §7), and
// the checkpoint that makes a run resumable to the same step.
//
// Per optimiser step: the initial state (pose 0 = ground truth, poses 1…N−1 = ground-truth pose 1, the first
// `fixed_poses` fixed, inverse depth 1), `iterations` calls of HybridFlowNet::step, losses summed over iterations
// with weight γ^(n−k−1) (pose 10, residual 0.01, flow 0.05), backward; with probability `restart_probability` the
// clip is run again from the detached final state (repeatedly, as DROID-SLAM; the inverse depths from the last
// iteration's up-sampled disparity, restart_disparity), the gradients accumulating. Then gradient-norm clipping,
// AdamW (or plain SGD, whose step is linear in the gradient), and the one-cycle learning rate of the next step. The
// restart draws come from an RNG seeded by (seed, step), so a resumed run makes the same decisions. A step whose
// loss or gradient is not finite is skipped (no parameter update) and counted. Data-parallel (a DataParallel group):
// every rank runs its own clips, the gradients are combined across ranks before clipping into the gradient of the mean
// over all ranks' clips (how each rank's backward is scaled: DdpGradients), and a step is skipped on every rank when
// any rank's loss or gradient is not finite, so the ranks' parameters stay identical.
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "fslam/net/hybrid_flow_net.h"
#include "fslam/train/gradient_scaler.h"
#include "fslam/train/one_cycle.h"

namespace fslam::train {

// AdamW is DROID-SLAM's and the paper's optimiser. Plain SGD (no momentum; weight decay added to the gradient) makes
// the update a linear function of the gradient, so two runs whose gradients agree to rounding agree after a step to
// lr times that rounding (the data-parallel test relies on it; AdamW's first steps are ±lr whatever the gradient).
enum class OptimizerKind { kAdamW, kSgd };
OptimizerKind parse_optimizer(const std::string& name);  // "adamw" | "sgd"
const char* optimizer_name(OptimizerKind kind);

// Data parallelism: what each rank backpropagates, and so what the update heads' 0.01 gradient gate sees.
//   kPerRank: its own loss, unscaled; the gradients are averaged over the ranks after the backward. The gate sees one
//     rank's clips, as in DROID-SLAM's train.py (DistributedDataParallel averages after each rank's backward), which
//     the paper's numbers come from. One process equivalent: the mean of per-clip gradients.
//   kGlobalBatch: its loss divided by the world size; the gradients are summed. Every gradient entry, at the gate too,
//     is the one of one process training on all ranks' clips as a batch.
// The two differ only where the gate acts.
enum class DdpGradients { kPerRank, kGlobalBatch };
DdpGradients parse_ddp_gradients(const std::string& name);  // "per_rank" | "global_batch"

// Mixed precision (CUDA only): the trainable convolutions and the frozen prior under CUDA autocast in bfloat16 or
// float16 (HybridFlowNet::set_autocast_dtype, PriorBranch::set_inference_dtype); the correlation volume, the BA,
// the pose algebra and the losses in float32 as without it. float16 scales the loss (GradientScaler).
enum class MixedPrecision { kNone, kBf16, kFp16 };
MixedPrecision parse_mixed_precision(const std::string& name);  // "none" | "bf16" | "fp16"
const char* mixed_precision_name(MixedPrecision amp);

struct TrainerOptions {
  int64_t iterations = 15;  // update iterations per run of a clip (≥ 1)
  double gamma = 0.9;       // weight γ^(n−k−1) of iteration k of n, in (0, 1]
  double pose_weight = 10.0, residual_weight = 0.01, flow_weight = 0.05;  // ≥ 0
  double target_weight = 0.0;        // ≥ 0; the target loss (losses.h), not DROID-SLAM's: 0 leaves it out
  double restart_probability = 0.2;  // in [0, 1)
  double clip_norm = 2.5;            // gradient-norm clip (> 0)
  double weight_decay = 1e-5;        // ≥ 0; the learning rate comes from `schedule`
  OptimizerKind optimizer = OptimizerKind::kAdamW;
  DdpGradients ddp_gradients = DdpGradients::kPerRank;
  MixedPrecision amp = MixedPrecision::kNone;  // not kNone: the model must be on a CUDA device
  OneCycleOptions schedule;
  uint64_t seed = 0;
  void check() const;
};

// A batch of clips: B clips of N frames at H×W; intrinsics at full resolution.
struct TrainBatch {
  at::Tensor images;      // [B, N, 3, H, W] uint8
  at::Tensor poses;       // [B, N, 7] ground truth, world→camera
  at::Tensor disps;       // [B, N, H, W] ground-truth inverse depth (0 = missing)
  at::Tensor intrinsics;  // [B, N, 4]
  at::Tensor ii, jj;      // [E]
};

// The batch on `device`: from the CPU to CUDA through pinned memory with non-blocking copies (ordered on the
// current stream before the step's kernels); unchanged when it is already there.
TrainBatch batch_on_device(const TrainBatch& batch, c10::Device device);

// DROID-SLAM's initial state of a batch: pose 0 and pose 1 from the ground truth, every later pose at pose 1, inverse
// depth 1 on the 1/8 grid, grid intrinsics, the batch's edges (hidden, mask and target undefined).
net::GraphState initial_graph_state(const TrainBatch& batch);

// Encodes the batch's frames once and runs `iterations` calls of HybridFlowNet::step on `state` (updated in place),
// calling `after_iteration(k, state, output)` after iteration k. Shared by training and validation. The BA is the
// model's with DROID-SLAM's training rule added: inverse depths above 10 reset to 0 after every BA step.
using IterationCallback = std::function<void(int64_t, const net::GraphState&, const net::StepOutput&)>;
void run_graph_iterations(net::HybridFlowNet& model, const TrainBatch& batch, net::GraphState& state,
                          int64_t iterations, const IterationCallback& after_iteration);

// The inverse depth a restart starts from: the last iteration's convex-upsampled disparity [B, N, 8h, 8w] sampled
// at rows and columns 3::8 (DROID-SLAM train.py: disp0 = disps_est[-1][:, :, 3::8, 3::8]), detached.
at::Tensor restart_disparity(const at::Tensor& upsampled);

// One run of a clip (DROID-SLAM train.py's model call and losses): `options.iterations` updates from the initial state
// with `poses` and `disps`, the losses summed over the iterations with weight γ^(n−k−1). The training step
// backpropagates `loss`; the whole-step gradient check differentiates it.
struct RunLosses {
  at::Tensor loss;  // pose_weight·pose + residual_weight·residual + flow_weight·flow + target_weight·target
  at::Tensor pose, residual, flow, target;  // the γ-weighted sums of each term (target 0 when its weight is 0)
  at::Tensor final_poses;                   // [B, N, 7] after the last iteration (carries the graph)
  at::Tensor next_disps;                    // a restart's inverse depths (restart_disparity), detached
  double rotation_error_deg = 0, translation_error = 0, flow_epe = 0;  // of the last iteration
};
RunLosses run_losses(net::HybridFlowNet& model, const TrainBatch& batch, const at::Tensor& poses,
                     const at::Tensor& disps, const TrainerOptions& options);

class DataParallel;

struct StepReport {
  int64_t step = 0;  // optimiser steps done after this one
  double loss = 0, pose_loss = 0, residual_loss = 0, flow_loss = 0, target_loss = 0;
  double rotation_error_deg = 0, translation_error = 0, flow_epe = 0;
  double lr = 0;  // learning rate used by this step
  // Data-parallel: the losses and errors are the means over the ranks (as one process with all clips as a batch).
  int64_t runs = 1;      // 1 + restarts
  bool skipped = false;  // non-finite loss or gradient: no update
};

class Trainer {
 public:
  // Trains on the device of the model's parameters (move the model first): each batch is copied there, losses and
  // optimiser state live there. With `parallel`, the model's parameters are first broadcast from rank 0 (identical
  // initial weights). options.amp sets the model's autocast and its prior's inference dtype; on the CPU anything but
  // kNone throws fslam::Error naming train.amp.
  Trainer(net::HybridFlowNet model, TrainerOptions options, std::shared_ptr<DataParallel> parallel = nullptr);
  ~Trainer();

  StepReport train_step(const TrainBatch& batch);

  int64_t step() const { return step_; }
  int64_t skipped_steps() const { return skipped_steps_; }
  net::HybridFlowNet& model() { return model_; }

  // Atomic (temporary file + rename). Holds the model, the optimiser state, the step, the skipped-step count,
  // the float16 loss scale, `config_yaml` (the resolved config) and `loader_position`.
  void save_checkpoint(const std::filesystem::path& path, const std::string& config_yaml,
                       int64_t loader_position) const;
  // Restores what save_checkpoint wrote, onto this trainer's device whatever device wrote it (CPU ↔ CUDA); returns
  // the loader position. Throws fslam::Error naming the file when it is missing, truncated, of another format
  // version, or its tensors do not fit the model.
  int64_t load_checkpoint(const std::filesystem::path& path);

 private:
  struct Optimizer;
  net::HybridFlowNet model_;
  TrainerOptions options_;
  OneCycleSchedule schedule_;
  std::unique_ptr<Optimizer> optimizer_;
  std::shared_ptr<DataParallel> parallel_;
  GradientScaler scaler_;  // used with MixedPrecision::kFp16 only
  c10::Device device_;
  int64_t step_ = 0;
  int64_t skipped_steps_ = 0;
};

// The config stored in a checkpoint (for `fslam export` and inspection), without loading the model.
std::string read_checkpoint_config(const std::filesystem::path& path);

}  // namespace fslam::train
