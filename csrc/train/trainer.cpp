#include "fslam/train/trainer.h"

#include <ATen/ATen.h>
#include <ATen/record_function.h>
#include <c10/core/DeviceGuard.h>
#include <torch/optim/adamw.h>
#include <torch/optim/sgd.h>
#include <torch/serialize/archive.h>

#include <cmath>
#include <optional>
#include <random>

#include "fslam/corr/corr_block.h"
#include "fslam/device/host_read.h"
#include "fslam/geom/projective.h"
#include "fslam/io/training_checkpoint.h"
#include "fslam/net/convex_upsample.h"
#include "fslam/train/distributed.h"
#include "fslam/train/losses.h"
#include "fslam/train/options_table.h"
#include "fslam/util/check.h"

namespace fslam::train {
namespace {

// DROID-SLAM's training BA (geom/ba.py BA) sets inverse depths above 10 to 0 after every step.
constexpr double kTrainingDispReset = 10.0;

// splitmix64 of (seed, step): independent, reproducible streams per optimiser step.
uint64_t step_seed(uint64_t seed, int64_t step) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (static_cast<uint64_t>(step) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

void check_batch(const TrainBatch& batch) {
  FSLAM_CHECK(batch.images.dim() == 5 && batch.images.size(2) == 3, "train batch: images must be [B, N, 3, H, W], got ",
              batch.images.sizes());
  const int64_t b = batch.images.size(0), n = batch.images.size(1);
  const int64_t h = batch.images.size(3), w = batch.images.size(4);
  FSLAM_CHECK(h % 8 == 0 && w % 8 == 0, "train batch: H and W must be multiples of 8, got ", h, "x", w);
  FSLAM_CHECK(n >= 2, "train batch: clips need at least 2 frames");
  FSLAM_CHECK(batch.poses.sizes() == at::IntArrayRef({b, n, 7}), "train batch: poses must be [", b, ", ", n,
              ", 7], got ", batch.poses.sizes());
  FSLAM_CHECK(batch.disps.sizes() == at::IntArrayRef({b, n, h, w}), "train batch: disps must be [", b, ", ", n, ", ", h,
              ", ", w, "], got ", batch.disps.sizes());
  FSLAM_CHECK(batch.intrinsics.sizes() == at::IntArrayRef({b, n, 4}), "train batch: intrinsics must be [", b, ", ", n,
              ", 4], got ", batch.intrinsics.sizes());
}

// One read for all gradients (a host synchronisation on a GPU), not one per parameter.
bool all_gradients_finite(const std::vector<at::Tensor>& parameters) {
  std::vector<at::Tensor> finite;
  for (const at::Tensor& p : parameters) {
    if (p.grad().defined()) finite.push_back(at::isfinite(p.grad()).all());
  }
  return finite.empty() || device::read_bool(at::stack(finite).all());
}

// torch::nn::utils::clip_grad_norm_ (2-norm) without its final read of the total norm (a host synchronisation on a
// GPU, for a value the trainer does not use): the same operations, so the same gradients.
void clip_gradient_norm(const std::vector<at::Tensor>& parameters, double max_norm) {
  std::vector<at::Tensor> norms;
  for (const at::Tensor& p : parameters) {
    if (p.grad().defined()) norms.push_back(p.grad().data().norm(2.0));
  }
  if (norms.empty()) return;
  const at::Tensor total_norm = norms.size() == 1 ? norms[0] : at::stack(norms).norm(2.0);
  const at::Tensor clip_coef = at::clamp(max_norm / (total_norm + 1e-6), std::nullopt, 1.0);
  for (const at::Tensor& p : parameters) {
    if (p.grad().defined()) p.grad().data().mul_(clip_coef);
  }
}

}  // namespace

OptimizerKind parse_optimizer(const std::string& name) {
  if (name == "adamw") return OptimizerKind::kAdamW;
  if (name == "sgd") return OptimizerKind::kSgd;
  throw Error("unknown optimizer '" + name + "' (train.optimizer: use adamw or sgd)");
}

DdpGradients parse_ddp_gradients(const std::string& name) {
  if (name == "per_rank") return DdpGradients::kPerRank;
  if (name == "global_batch") return DdpGradients::kGlobalBatch;
  throw Error("unknown data-parallel gradient mode '" + name + "' (train.ddp_gradients: use per_rank or global_batch)");
}

MixedPrecision parse_mixed_precision(const std::string& name) {
  if (name == "none") return MixedPrecision::kNone;
  if (name == "bf16") return MixedPrecision::kBf16;
  if (name == "fp16") return MixedPrecision::kFp16;
  throw Error("unknown mixed precision '" + name + "' (train.amp: use none, bf16 or fp16)");
}

const char* mixed_precision_name(MixedPrecision amp) {
  switch (amp) {
    case MixedPrecision::kBf16:
      return "bf16";
    case MixedPrecision::kFp16:
      return "fp16";
    default:
      return "none";
  }
}

const char* optimizer_name(OptimizerKind kind) {
  return kind == OptimizerKind::kSgd ? "sgd" : "adamw";
}

const util::OptionTable<TrainerOptions>& trainer_options_table() {
  static const util::OptionTable<TrainerOptions> table = [] {
    using util::at_least;
    using Options = TrainerOptions;
    util::OptionTable<Options> t;
    t.add("iterations", &Options::iterations, "update iterations per clip", at_least<int64_t>(1))
        .add("gamma", &Options::gamma, "weight gamma^(n-k-1) of iteration k", util::above_and_at_most(0.0, 1.0))
        .add("pose_weight", &Options::pose_weight, "weight of the pose loss", at_least(0.0))
        .add("residual_weight", &Options::residual_weight, "weight of the residual loss", at_least(0.0))
        .add("flow_weight", &Options::flow_weight, "weight of the flow loss", at_least(0.0))
        .add("target_weight", &Options::target_weight,
             "weight of the target loss (the update's flow against the ground truth's; 0: DROID-SLAM's losses only)",
             at_least(0.0))
        .add("restart_probability", &Options::restart_probability,
             "probability of a second run of a clip from its last state", util::at_least_and_below(0.0, 1.0))
        .add("clip_norm", &Options::clip_norm, "gradient-norm clip", util::greater_than(0.0))
        .add("weight_decay", &Options::weight_decay, "AdamW weight decay", at_least(0.0))
        .add_enum("optimizer", &Options::optimizer, {{"adamw", OptimizerKind::kAdamW}, {"sgd", OptimizerKind::kSgd}},
                  "adamw (DROID-SLAM, the paper) | sgd (plain, no momentum)")
        .add_enum("ddp_gradients", &Options::ddp_gradients,
                  {{"per_rank", DdpGradients::kPerRank}, {"global_batch", DdpGradients::kGlobalBatch}},
                  "per_rank (DROID-SLAM's DDP: the gradient gate sees one rank's clips) | global_batch")
        .add_enum("amp", &Options::amp,
                  {{"none", MixedPrecision::kNone}, {"bf16", MixedPrecision::kBf16}, {"fp16", MixedPrecision::kFp16}},
                  "CUDA autocast of the convolutions and prior; fp16 scales the loss")
        .add_table("schedule", &Options::schedule, one_cycle_options_table());
    return t;
  }();
  return table;
}

void TrainerOptions::check() const {
  trainer_options_table().check(*this, "trainer");
}

struct Trainer::Optimizer {
  std::unique_ptr<torch::optim::Optimizer> optimizer;
};

TrainBatch batch_on_device(const TrainBatch& batch, c10::Device device) {
  if (batch.images.device() == device) return batch;
  const bool pin = device.is_cuda() && batch.images.device().is_cpu();
  // Pinned memory belongs to the current CUDA device's context: pinned without the guard, a worker on cuda:N would
  // make a context on GPU 0 (every worker of a machine on GPU 0's memory).
  const c10::OptionalDeviceGuard target_device(pin ? std::optional<c10::Device>(device) : std::nullopt);
  auto move = [&](const at::Tensor& t) { return (pin ? t.pin_memory() : t).to(device, /*non_blocking=*/pin); };
  TrainBatch out;
  out.images = move(batch.images);
  out.poses = move(batch.poses);
  out.disps = move(batch.disps);
  out.intrinsics = move(batch.intrinsics);
  out.ii = move(batch.ii);
  out.jj = move(batch.jj);
  return out;
}

net::GraphState initial_graph_state(const TrainBatch& batch) {
  net::GraphState state;
  state.poses = batch.poses.narrow(1, 1, 1).expand_as(batch.poses).clone();
  state.poses.narrow(1, 0, 1).copy_(batch.poses.narrow(1, 0, 1));
  state.disps =
      at::ones({batch.images.size(0), batch.images.size(1), batch.images.size(3) / 8, batch.images.size(4) / 8},
               batch.disps.options());
  state.intrinsics = batch.intrinsics / 8.0;
  state.ii = batch.ii;
  state.jj = batch.jj;
  return state;
}

at::Tensor restart_disparity(const at::Tensor& upsampled) {
  return upsampled.detach().slice(2, 3, at::indexing::None, 8).slice(3, 3, at::indexing::None, 8).contiguous();
}

void run_graph_iterations(net::HybridFlowNet& model, const TrainBatch& batch, net::GraphState& state,
                          int64_t iterations, const IterationCallback& after_iteration) {
  const net::FrameFeatures features = model->encode(batch.images);
  const corr::CorrBlock correlation = [&] {
    RECORD_USER_SCOPE("fslam::correlation volume");  // the stages: fslam/net/stage_profiler.h
    return corr::CorrBlock(features.descriptor, batch.ii, batch.jj, model->options().corr);
  }();
  const net::HybridFlowNetImpl::CorrelationLookup lookup = [&correlation](const at::Tensor& coords) {
    return correlation(coords);
  };
  ba::BaOptions ba = model->options().ba;
  ba.reset_disp_above = kTrainingDispReset;
  for (int64_t k = 0; k < iterations; ++k) {
    const net::StepOutput out = model->step(state, lookup, features, ba);
    after_iteration(k, state, out);
  }
}

RunLosses run_losses(net::HybridFlowNet& model, const TrainBatch& batch, const at::Tensor& poses,
                     const at::Tensor& disps, const TrainerOptions& options) {
  const net::GraphState initial = initial_graph_state(batch);
  net::GraphState state = initial;
  state.poses = poses;
  state.disps = disps;
  RunLosses out;
  out.pose = at::zeros({}, batch.disps.options());
  out.residual = at::zeros({}, batch.disps.options());
  out.flow = at::zeros({}, batch.disps.options());
  out.target = at::zeros({}, batch.disps.options());
  const std::optional<GridFlowTruth> grid_truth =
      options.target_weight > 0.0 ? std::optional<GridFlowTruth>(grid_flow_truth(
                                        batch.poses, batch.disps, initial.intrinsics, batch.ii, batch.jj))
                                  : std::nullopt;
  run_graph_iterations(
      model, batch, state, options.iterations,
      [&](int64_t k, const net::GraphState& current, const net::StepOutput& step) {
        RECORD_USER_SCOPE("fslam::losses");
        const double weight = std::pow(options.gamma, static_cast<double>(options.iterations - k - 1));
        const bool last = k + 1 == options.iterations;
        const LossMetrics metrics = last ? LossMetrics::kRead : LossMetrics::kSkip;
        const PoseLoss pose = geodesic_pose_loss(batch.poses, current.poses, batch.ii, batch.jj, metrics);
        const geom::EdgeProjection projection =
            geom::project_edges(current.poses, current.disps, initial.intrinsics, batch.ii, batch.jj, false);
        // Rows in front of camera j count, inside the image or not, as the BA's flow rows (DROID-SLAM
        // train.py).
        const at::Tensor residual = residual_loss(step.target, projection.coords, projection.in_front);
        const at::Tensor upsampled = net::upsample_disparity(current.disps, step.upmask);
        const FlowLoss flow = flow_loss(batch.poses, batch.disps, current.poses, upsampled, batch.intrinsics, metrics);
        out.pose = out.pose + weight * pose.loss;
        out.residual = out.residual + weight * residual;
        out.flow = out.flow + weight * flow.loss;
        if (grid_truth) out.target = out.target + weight * target_flow_loss(step.target, *grid_truth);
        if (last) {
          out.next_disps = restart_disparity(upsampled);
          out.rotation_error_deg = pose.rotation_error_deg;
          out.translation_error = pose.translation_error;
          out.flow_epe = flow.epe;
        }
      });
  out.final_poses = state.poses;
  out.loss = options.pose_weight * out.pose + options.residual_weight * out.residual + options.flow_weight * out.flow +
             options.target_weight * out.target;
  return out;
}

Trainer::Trainer(net::HybridFlowNet model, TrainerOptions options, std::shared_ptr<DataParallel> parallel)
    : model_(std::move(model)),
      options_(std::move(options)),
      schedule_(options_.schedule),
      parallel_(std::move(parallel)),
      device_(model_->parameters().front().device()) {
  options_.check();
  if (options_.amp != MixedPrecision::kNone) {
    FSLAM_CHECK(device_.is_cuda(), "train.amp '", mixed_precision_name(options_.amp),
                "' is CUDA autocast, but the model is on ", device_.str(), " (set train.amp=none on the CPU)");
    const at::ScalarType dtype = options_.amp == MixedPrecision::kBf16 ? at::kBFloat16 : at::kHalf;
    model_->set_autocast_dtype(dtype);
    if (model_->prior_branch() != nullptr) model_->prior_branch()->set_inference_dtype(dtype);
  }
  if (parallel_ != nullptr) {
    at::NoGradGuard no_grad;
    parallel_->broadcast_from_rank0(model_->parameters());
    parallel_->broadcast_from_rank0(model_->buffers());
  }
  // Only the trainable parameters: the frozen prior branch has requires_grad = false.
  std::vector<at::Tensor> trainable;
  for (const at::Tensor& p : model_->parameters()) {
    if (p.requires_grad()) trainable.push_back(p);
  }
  optimizer_ = std::make_unique<Optimizer>();
  if (options_.optimizer == OptimizerKind::kSgd) {
    optimizer_->optimizer = std::make_unique<torch::optim::SGD>(
        trainable, torch::optim::SGDOptions(schedule_.lr(0)).weight_decay(options_.weight_decay));
  } else {
    optimizer_->optimizer = std::make_unique<torch::optim::AdamW>(
        trainable, torch::optim::AdamWOptions(schedule_.lr(0)).weight_decay(options_.weight_decay));
  }
}

Trainer::~Trainer() = default;

StepReport Trainer::train_step(const TrainBatch& host_batch) {
  check_batch(host_batch);
  const TrainBatch batch = batch_on_device(host_batch, device_);
  FSLAM_CHECK(step_ < options_.schedule.total_steps, "training already reached its total_steps (",
              options_.schedule.total_steps, ")");
  model_->train();
  const double lr = schedule_.lr(step_);
  for (auto& group : optimizer_->optimizer->param_groups()) group.options().set_lr(lr);
  optimizer_->optimizer->zero_grad();

  const net::GraphState initial = initial_graph_state(batch);
  at::Tensor poses = initial.poses, disps = initial.disps;

  std::mt19937_64 rng(step_seed(options_.seed, step_));
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  StepReport report;
  report.lr = lr;
  report.runs = 0;
  bool losses_finite = true;
  // One run, then another from the detached final state while the draw falls below restart_probability.
  double draw = 0.0;
  do {
    draw = uniform(rng);
    ++report.runs;
    const RunLosses run = run_losses(model_, batch, poses, disps, options_);
    const at::Tensor& loss = run.loss;
    report.rotation_error_deg = run.rotation_error_deg;
    report.translation_error = run.translation_error;
    report.flow_epe = run.flow_epe;
    // One read for the five (float32 values are exact in float64).
    const at::Tensor values =
        device::read_to_host(at::stack({loss.to(at::kDouble), run.pose.to(at::kDouble), run.residual.to(at::kDouble),
                                        run.flow.to(at::kDouble), run.target.to(at::kDouble)})
                                 .detach(),
                             at::kDouble);
    const double loss_value = values[0].item<double>();
    report.loss += loss_value;
    report.pose_loss += values[1].item<double>();
    report.residual_loss += values[2].item<double>();
    report.flow_loss += values[3].item<double>();
    report.target_loss += values[4].item<double>();
    // A non-finite loss skips this rank's backward (its gradients would be garbage); the step is skipped below.
    if (std::isfinite(loss_value)) {
      // Data-parallel, global_batch: each rank's loss is its share of the global batch mean, so every gradient entry
      // (at the gradient gate too) is the one the global batch would have, and the sum over the ranks is the global
      // batch's gradient. per_rank: the unscaled loss, averaged after the backward (DdpGradients).
      const bool share = parallel_ != nullptr && options_.ddp_gradients == DdpGradients::kGlobalBatch;
      RECORD_USER_SCOPE("fslam::backward");
      at::Tensor backward_loss = share ? loss / static_cast<double>(parallel_->world_size()) : loss;
      if (options_.amp == MixedPrecision::kFp16) backward_loss = backward_loss * scaler_.scale();
      backward_loss.backward();
    } else {
      losses_finite = false;
    }
    poses = run.final_poses.detach();
    disps = run.next_disps;
  } while (draw < options_.restart_probability);

  const std::vector<at::Tensor> parameters = model_->parameters();
  // float16: the gradients are those of the scaled loss until divided by the scale below.
  const double unscale = options_.amp == MixedPrecision::kFp16 ? 1.0 / scaler_.scale() : 1.0;
  const bool finite = losses_finite && all_gradients_finite(parameters);
  report.skipped = parallel_ != nullptr ? !parallel_->all_ranks(finite) : !finite;
  if (parallel_ != nullptr) {
    const std::vector<double> means = parallel_->mean_over_ranks(
        {report.loss, report.pose_loss, report.residual_loss, report.flow_loss, report.target_loss,
         report.rotation_error_deg, report.translation_error, report.flow_epe});
    report.loss = means[0];
    report.pose_loss = means[1];
    report.residual_loss = means[2];
    report.flow_loss = means[3];
    report.target_loss = means[4];
    report.rotation_error_deg = means[5];
    report.translation_error = means[6];
    report.flow_epe = means[7];
    if (!report.skipped) {
      RECORD_USER_SCOPE("fslam::gradient all-reduce");
      const bool average = options_.ddp_gradients == DdpGradients::kPerRank;
      parallel_->sum_gradients(parameters,
                               unscale * (average ? 1.0 / static_cast<double>(parallel_->world_size()) : 1.0));
    }
  } else if (!report.skipped && unscale != 1.0) {
    at::NoGradGuard no_grad;
    for (const at::Tensor& p : parameters) {
      if (p.grad().defined()) p.grad().mul_(unscale);
    }
  }
  if (options_.amp == MixedPrecision::kFp16) scaler_.update(report.skipped);
  if (report.skipped) {
    optimizer_->optimizer->zero_grad();
    ++skipped_steps_;
  } else {
    RECORD_USER_SCOPE("fslam::optimiser");
    clip_gradient_norm(parameters, options_.clip_norm);
    optimizer_->optimizer->step();
  }
  ++step_;
  report.step = step_;
  return report;
}

void Trainer::save_checkpoint(const std::filesystem::path& path, const std::string& config_yaml,
                              int64_t loader_position) const {
  io::TrainingCheckpointHeader header;
  header.step = step_;
  header.skipped_steps = skipped_steps_;
  header.loader_position = loader_position;
  header.config_yaml = config_yaml;
  header.prior = net::prior_kind_name(model_->options().prior);
  header.optimizer_kind = optimizer_name(options_.optimizer);
  header.amp_scale = scaler_.scale();
  header.amp_growth_tracker = scaler_.growth_tracker();
  torch::serialize::OutputArchive model_archive, optimizer_archive;
  model_->save(model_archive);
  optimizer_->optimizer->save(optimizer_archive);
  io::write_training_checkpoint(path, header, model_archive, optimizer_archive);
}

int64_t Trainer::load_checkpoint(const std::filesystem::path& path) {
  io::TrainingCheckpoint checkpoint = io::read_training_checkpoint(path, device_);
  const io::TrainingCheckpointHeader& header = checkpoint.header;
  FSLAM_CHECK(header.prior == net::prior_kind_name(model_->options().prior), "checkpoint '", path.string(),
              "' was trained with prior '", header.prior, "', the model has prior '",
              net::prior_kind_name(model_->options().prior), "'");
  // Checkpoints written before the optimiser was selectable hold AdamW's state.
  const std::string saved_optimizer = header.optimizer_kind.value_or(optimizer_name(OptimizerKind::kAdamW));
  FSLAM_CHECK(saved_optimizer == optimizer_name(options_.optimizer), "checkpoint '", path.string(),
              "' holds the state of optimizer '", saved_optimizer, "', this run uses train.optimizer '",
              optimizer_name(options_.optimizer), "'");
  try {
    model_->load(checkpoint.model);
    optimizer_->optimizer->load(checkpoint.optimizer);
  } catch (const c10::Error& error) {
    throw Error("checkpoint '" + path.string() + "' does not fit this model: " + error.what_without_backtrace());
  }
  // The float16 loss scale continues where it was (checkpoints of runs without it keep the initial scale).
  if (header.amp_scale && header.amp_growth_tracker) scaler_.restore(*header.amp_scale, *header.amp_growth_tracker);
  step_ = header.step;
  skipped_steps_ = header.skipped_steps;
  return header.loader_position;
}

std::string read_checkpoint_config(const std::filesystem::path& path) {
  return io::read_training_checkpoint(path, c10::Device(c10::kCPU)).header.config_yaml;
}

}  // namespace fslam::train
