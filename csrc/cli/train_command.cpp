// `fslam train --config configs/train/tartanair.yaml [key=value ...] [--resume]`: trains the Hybrid Flow Network
// + BA end to end (fslam/train/training_run.h). SIGINT/SIGTERM checkpoint and stop; --resume continues from the
// newest checkpoint of train.output. Data-parallel: `--nproc N` runs N workers on this machine (`--nproc` alone: one
// per visible GPU), worker r on cuda:r; a worker started with RANK / WORLD_SIZE / LOCAL_RANK / MASTER_ADDR /
// MASTER_PORT in its environment joins that group (NCCL on CUDA, Gloo on the CPU).
#include <spdlog/spdlog.h>
#include <torch/cuda.h>

#include <memory>

#include "command.h"
#include "fslam/io/model_config.h"
#include "fslam/train/training_run.h"
#include "fslam/train/worker_launcher.h"
#include "fslam/util/check.h"
#include "stop_on_signal.h"

namespace fslam::cli {
namespace {

// The train.*, model.* and data.* keys over TrainingRunOptions. The train keys are DROID-SLAM train.py's
// vocabulary (lr, steps, ...) rather than field paths (trainer.schedule.max_lr): the table is the declared mapping,
// and `fslam config --describe` prints it. runtime.seed seeds both the trainer and the loader.
const util::OptionTable<train::TrainingRunOptions>& training_run_table() {
  using Run = train::TrainingRunOptions;
  static const util::OptionTable<Run> table = [] {
    using util::at_least;
    using util::greater_than;
    using util::in_range;
    util::OptionTable<Run> t;
    t.add("train.data_root", &Run::data_root, "TartanAir layout (real TartanAir or `fslam synth` output)")
        .add("train.output", &Run::output_dir, "config.yaml, log.csv, checkpoints/")
        .add(
            "train.steps", [](Run& o) -> int64_t& { return o.trainer.schedule.total_steps; },
            "optimiser steps (the one-cycle schedule's length)", greater_than<int64_t>(1))
        .add("train.batch", &Run::batch, "clips per step (per worker)", at_least<int64_t>(1))
        .add(
            "train.iterations", [](Run& o) -> int64_t& { return o.trainer.iterations; }, "update iterations per clip",
            at_least<int64_t>(1))
        .add(
            "train.lr", [](Run& o) -> double& { return o.trainer.schedule.max_lr; },
            "the one-cycle schedule's peak learning rate", greater_than(0.0))
        .add(
            "train.weight_decay", [](Run& o) -> double& { return o.trainer.weight_decay; }, "AdamW weight decay",
            at_least(0.0))
        .add_enum(
            "train.optimizer", [](Run& o) -> train::OptimizerKind& { return o.trainer.optimizer; },
            {{"adamw", train::OptimizerKind::kAdamW}, {"sgd", train::OptimizerKind::kSgd}},
            "adamw (DROID-SLAM, the paper) | sgd (plain, no momentum)")
        .add_enum(
            "train.ddp_gradients", [](Run& o) -> train::DdpGradients& { return o.trainer.ddp_gradients; },
            {{"per_rank", train::DdpGradients::kPerRank}, {"global_batch", train::DdpGradients::kGlobalBatch}},
            "per_rank (DROID-SLAM's DDP: the gradient gate sees one rank's clips) | global_batch")
        .add_enum(
            "train.amp", [](Run& o) -> train::MixedPrecision& { return o.trainer.amp; },
            {{"none", train::MixedPrecision::kNone},
             {"bf16", train::MixedPrecision::kBf16},
             {"fp16", train::MixedPrecision::kFp16}},
            "CUDA autocast of the convolutions and prior; fp16 scales the loss")
        .add(
            "train.pct_start", [](Run& o) -> double& { return o.trainer.schedule.pct_start; },
            "fraction of the steps spent warming up", in_range(0.0, 1.0))
        .add_enum(
            "train.anneal", [](Run& o) -> train::Anneal& { return o.trainer.schedule.anneal; },
            {{"cos", train::Anneal::kCos}, {"linear", train::Anneal::kLinear}},
            "cos (PyTorch's OneCycleLR default, DROID-SLAM train.py) | linear")
        .add(
            "train.clip_norm", [](Run& o) -> double& { return o.trainer.clip_norm; }, "gradient-norm clip",
            greater_than(0.0))
        .add(
            "train.gamma", [](Run& o) -> double& { return o.trainer.gamma; }, "weight gamma^(n-k-1) of iteration k",
            in_range(0.0, 1.0))
        .add(
            "train.pose_weight", [](Run& o) -> double& { return o.trainer.pose_weight; }, "weight of the pose loss",
            at_least(0.0))
        .add(
            "train.residual_weight", [](Run& o) -> double& { return o.trainer.residual_weight; },
            "weight of the residual loss", at_least(0.0))
        .add(
            "train.flow_weight", [](Run& o) -> double& { return o.trainer.flow_weight; }, "weight of the flow loss",
            at_least(0.0))
        .add(
            "train.restart_probability", [](Run& o) -> double& { return o.trainer.restart_probability; },
            "probability of a second run of a clip from its last state", in_range(0.0, 1.0))
        .add("train.checkpoint_every", &Run::checkpoint_every, "steps between checkpoints", at_least<int64_t>(1))
        .add("train.log_every", &Run::log_every, "steps between progress lines and log.csv rows", at_least<int64_t>(1))
        .add("train.max_skipped_in_row", &Run::max_skipped_in_row,
             "stop after this many non-finite (skipped) steps in a row", at_least<int64_t>(1))
        .add("train.validate_every", &Run::validate_every, "steps between validations (0: never)", at_least<int64_t>(0))
        .add("train.validation_clips", &Run::validation_clips, "clips of the fixed validation set",
             at_least<int64_t>(1));
    io::add_model_section(t, &Run::model, &Run::prior_weights);
    t.add(
         "data.frames", [](Run& o) -> int64_t& { return o.clip.frames; }, "frames per clip", at_least<int64_t>(2))
        .add(
            "data.height", [](Run& o) -> int64_t& { return o.clip.height; }, "crop height (a multiple of 8)")
        .add(
            "data.width", [](Run& o) -> int64_t& { return o.clip.width; }, "crop width (a multiple of 8)")
        .add(
            "data.min_flow", [](Run& o) -> double& { return o.clip.min_flow; },
            "least mean flow between consecutive clip frames (px)", at_least(0.0))
        .add(
            "data.max_flow", [](Run& o) -> double& { return o.clip.max_flow; },
            "most mean flow between consecutive clip frames (px)", at_least(0.0))
        .add(
            "data.augment", [](Run& o) -> bool& { return o.clip.augment; }, "colour jitter, grayscale, random scale")
        .add(
            "data.normalize_by_quantile", [](Run& o) -> bool& { return o.clip.normalize_by_quantile; },
            "DPVO's quantile scale rule (false: DROID-SLAM's mean)")
        .add(
            "data.depth_scale", [](Run& o) -> double& { return o.dataset.depth_scale; },
            "depths and translations divided by this", greater_than(0.0))
        .add(
            "data.workers", [](Run& o) -> int64_t& { return o.loader.workers; }, "clip loader threads",
            at_least<int64_t>(1))
        .add(
            "data.queue", [](Run& o) -> int64_t& { return o.loader.queue_size; }, "clips prepared ahead",
            at_least<int64_t>(1));
    return t;
  }();
  return table;
}

train::TrainingRunOptions to_run_options(const io::Config& config, bool resume) {
  train::TrainingRunOptions o = training_run_table().read(config);
  o.resume = resume;
  o.config_yaml = config.dump();
  o.trainer.seed = o.loader.seed = static_cast<uint64_t>(config.get_int("runtime.seed"));
  return o;
}

// `--nproc N`, or `--nproc` alone: every visible GPU (on a CUDA device only; CPU workers are counted explicitly).
int64_t workers_from_nproc(const std::string& text, const c10::Device& device) {
  if (text.empty()) {
    FSLAM_CHECK(device.is_cuda(), "train: --nproc without a value starts one worker per GPU, but runtime.device is ",
                device.str(), "; give the number of CPU workers (--nproc N)");
    return static_cast<int64_t>(torch::cuda::device_count());
  }
  int64_t workers = 0;
  size_t used = 0;
  try {
    workers = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  FSLAM_CHECK(used == text.size() && workers >= 1, "train: --nproc must be a number >= 1, got '", text, "'");
  if (device.is_cuda()) {
    const int64_t gpus = static_cast<int64_t>(torch::cuda::device_count());
    FSLAM_CHECK(workers <= gpus, "train: --nproc ", workers, " on CUDA needs a GPU per worker, and ", gpus,
                " are visible (CUDA_VISIBLE_DEVICES)");
  }
  return workers;
}

std::string format_duration(double seconds) {
  const int64_t s = static_cast<int64_t>(seconds);
  char text[32];
  std::snprintf(text, sizeof(text), "%lld:%02lld:%02lld", static_cast<long long>(s / 3600),
                static_cast<long long>(s / 60 % 60), static_cast<long long>(s % 60));
  return text;
}

}  // namespace

const CommandConfig& train_command_config() {
  static const CommandConfig command{"train", training_run_table().yaml(), io::model_renamed_keys(),
                                     [](const io::Config& config) { to_run_options(config, false).check_values(); },
                                     training_run_table().describe()};
  return command;
}

void add_train_command(CLI::App& app) {
  CLI::App* command =
      app.add_subcommand("train", "train the Hybrid Flow Network + Bi-Consistent BA on TartanAir clips");
  auto options = std::make_shared<ConfigOptions>();
  auto resume = std::make_shared<bool>(false);
  auto nproc_text = std::make_shared<std::string>();
  add_config_options(*command, *options);
  command->add_flag("--resume", *resume, "continue from the newest checkpoint in train.output");
  CLI::Option* nproc_option =
      command
          ->add_option("--nproc", *nproc_text,
                       "data-parallel workers on this machine, worker r on cuda:r (NCCL) or the CPU (Gloo); each "
                       "gets train.batch clips. Without a value: one per visible GPU")
          ->expected(0, 1);
  command->callback([options, resume, nproc_text, nproc_option] {
    const io::Config config = resolve_config(train_command_config(), *options);
    train::TrainingRunOptions run = to_run_options(config, *resume);
    const std::optional<train::DistributedEnvironment> environment = train::distributed_environment_from_env();
    run.device = train::training_device(config.get_string("runtime.device"), environment ? environment->local_rank : 0,
                                        environment ? environment->world_size : 1);
    const int64_t nproc = nproc_option->count() == 0 ? 1 : workers_from_nproc(*nproc_text, run.device);
    if (nproc > 1 && !environment) {
      spdlog::info("train: starting {} data-parallel workers on {}", nproc,
                   run.device.is_cuda() ? run.device.str() + ".." : "cpu");
      train::WorkerLaunchOptions launch;
      launch.workers = nproc;
      train::run_local_workers(train::own_command_line(), launch);
      return;
    }
    if (environment && environment->world_size > 1) {
      run.parallel = std::make_shared<train::DataParallel>(*environment, run.device);
      spdlog::info("train: rank {} of {} ({})", run.parallel->rank(), run.parallel->world_size(),
                   run.parallel->backend_name());
    }
    const StopOnSignal stop;  // SIGINT/SIGTERM: checkpoint and stop
    spdlog::info("train: data {}, output {}, {} steps on {}{}", run.data_root.string(), run.output_dir.string(),
                 run.trainer.schedule.total_steps, run.device.str(), *resume ? " (resuming)" : "");
    const train::TrainingRunSummary summary = train::run_training(
        run,
        [](const train::TrainingProgress& p) {
          const train::StepReport& r = p.report;
          spdlog::info(
              "step {}/{} loss {:.4f} (pose {:.4f} res {:.4f} flow {:.4f}) rot {:.3f}° tr {:.4f} epe {:.2f} "
              "lr {:.3e} {:.2f} steps/s ETA {}{}",
              r.step, p.total_steps, r.loss, r.pose_loss, r.residual_loss, r.flow_loss, r.rotation_error_deg,
              r.translation_error, r.flow_epe, r.lr, p.steps_per_second, format_duration(p.eta_seconds),
              r.skipped ? " [skipped: non-finite]" : "");
        },
        stop.flag(),
        [](int64_t step, const train::ValidationReport& v) {
          spdlog::info("validation at step {}: {} clips, rot {:.3f}° tr {:.4f} epe {:.3f} px ({:.1f} s)", step, v.clips,
                       v.rotation_error_deg, v.translation_error, v.flow_epe, v.seconds);
        });
    spdlog::info("train: steps {} → {} in {}, {} skipped, checkpoint {}", summary.start_step, summary.end_step,
                 format_duration(summary.seconds), summary.skipped_steps, summary.last_checkpoint.string());
    if (summary.removed_temporaries > 0) {
      spdlog::info("train: removed {} temporary file(s) of writes that a killed run left in {}",
                   summary.removed_temporaries, run.output_dir.string());
    }
    if (summary.interrupted) throw Error("training interrupted by a signal; resume with --resume");
  });
}

}  // namespace fslam::cli
