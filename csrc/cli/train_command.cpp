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

const std::string kTrainDefaults = std::string(R"(train:
  data_root: ""             # TartanAir layout (real TartanAir or `fslam synth` output)
  output: runs/train        # config.yaml, log.csv, checkpoints/
  steps: 300000             # optimiser steps (the one-cycle schedule's length)
  batch: 1                  # clips per step
  iterations: 15            # update iterations per clip
  lr: 3.5e-4
  weight_decay: 1.0e-5
  optimizer: adamw          # adamw (DROID-SLAM, the paper) | sgd (plain, no momentum)
  ddp_gradients: per_rank   # per_rank (DROID-SLAM's DDP: the gradient gate sees one rank's clips) | global_batch
  amp: none                 # none | bf16 | fp16 (CUDA autocast of the convolutions and prior; fp16 scales the loss)
  pct_start: 0.01
  anneal: cos               # cos (PyTorch's OneCycleLR default, DROID-SLAM train.py) | linear
  clip_norm: 2.5
  gamma: 0.9
  pose_weight: 10.0
  residual_weight: 0.01
  flow_weight: 0.05
  restart_probability: 0.2
  checkpoint_every: 1000
  log_every: 10
  max_skipped_in_row: 20    # stop after this many non-finite (skipped) steps in a row
  validate_every: 0         # steps between validations on the validation sequences (0: never)
  validation_clips: 8
)") + io::model_config_defaults() + R"(data:
  frames: 6
  height: 384
  width: 512
  min_flow: 8.0
  max_flow: 96.0
  augment: true
  normalize_by_quantile: false
  depth_scale: 5.0
  workers: 2
  queue: 8
)";

train::TrainingRunOptions to_run_options(const io::Config& c, bool resume) {
  train::TrainingRunOptions o;
  o.data_root = c.get_string("train.data_root");
  o.output_dir = c.get_string("train.output");
  o.batch = c.get_int("train.batch");
  o.checkpoint_every = c.get_int("train.checkpoint_every");
  o.log_every = c.get_int("train.log_every");
  o.max_skipped_in_row = c.get_int("train.max_skipped_in_row");
  o.validate_every = c.get_int("train.validate_every");
  o.validation_clips = c.get_int("train.validation_clips");
  o.resume = resume;
  o.config_yaml = c.dump();
  o.trainer.iterations = c.get_int("train.iterations");
  o.trainer.gamma = c.get_double("train.gamma");
  o.trainer.pose_weight = c.get_double("train.pose_weight");
  o.trainer.residual_weight = c.get_double("train.residual_weight");
  o.trainer.flow_weight = c.get_double("train.flow_weight");
  o.trainer.restart_probability = c.get_double("train.restart_probability");
  o.trainer.clip_norm = c.get_double("train.clip_norm");
  o.trainer.weight_decay = c.get_double("train.weight_decay");
  o.trainer.optimizer = train::parse_optimizer(c.get_string("train.optimizer"));
  o.trainer.ddp_gradients = train::parse_ddp_gradients(c.get_string("train.ddp_gradients"));
  o.trainer.amp = train::parse_mixed_precision(c.get_string("train.amp"));
  o.trainer.seed = static_cast<uint64_t>(c.get_int("runtime.seed"));
  o.trainer.schedule.max_lr = c.get_double("train.lr");
  o.trainer.schedule.total_steps = c.get_int("train.steps");
  o.trainer.schedule.pct_start = c.get_double("train.pct_start");
  o.trainer.schedule.anneal = train::parse_anneal(c.get_string("train.anneal"));
  o.model = io::model_options_from_config(c);
  o.prior_weights = c.get_string("model.prior_weights");
  o.clip.frames = c.get_int("data.frames");
  o.clip.height = c.get_int("data.height");
  o.clip.width = c.get_int("data.width");
  o.clip.min_flow = c.get_double("data.min_flow");
  o.clip.max_flow = c.get_double("data.max_flow");
  o.clip.augment = c.get_bool("data.augment");
  o.clip.normalize_by_quantile = c.get_bool("data.normalize_by_quantile");
  o.dataset.depth_scale = c.get_double("data.depth_scale");
  o.loader.workers = c.get_int("data.workers");
  o.loader.queue_size = c.get_int("data.queue");
  o.loader.seed = static_cast<uint64_t>(c.get_int("runtime.seed"));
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

const std::string& train_config_defaults() {
  return kTrainDefaults;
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
    const io::Config config = resolve_config(train_config_defaults(), "train", *options);
    train::TrainingRunOptions run = to_run_options(config, *resume);
    const std::optional<train::DistributedEnvironment> environment = train::distributed_environment_from_env();
    run.device = train::training_device(config.get_string("runtime.device"), environment ? environment->local_rank : 0);
    const int64_t nproc = nproc_option->count() == 0 ? 1 : workers_from_nproc(*nproc_text, run.device);
    if (nproc > 1 && !environment) {
      spdlog::info("train: starting {} data-parallel workers on {}", nproc, run.device.is_cuda() ? "cuda:0.." : "cpu");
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
