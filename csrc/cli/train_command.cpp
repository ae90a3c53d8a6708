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
#include "fslam/train/options_table.h"
#include "fslam/train/training_run.h"
#include "fslam/train/worker_launcher.h"
#include "fslam/util/check.h"
#include "stop_on_signal.h"

namespace fslam::cli {
namespace {

train::TrainingRunOptions to_run_options(const io::Config& config, bool resume) {
  train::TrainingRunOptions o = train::training_run_options_table().read(config);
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
  static const CommandConfig command{"train", train::training_run_options_table().yaml(), io::model_renamed_keys(),
                                     [](const io::Config& config) { to_run_options(config, false).check_values(); },
                                     train::training_run_options_table().describe()};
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
              "step {}/{} loss {:.4f} (pose {:.4f} res {:.4f} flow {:.4f} target {:.4f}) "
              "rot {:.3f}° tr {:.4f} epe {:.2f} lr {:.3e} {:.2f} steps/s ETA {}{}",
              r.step, p.total_steps, r.loss, r.pose_loss, r.residual_loss, r.flow_loss, r.target_loss,
              r.rotation_error_deg, r.translation_error, r.flow_epe, r.lr, p.steps_per_second,
              format_duration(p.eta_seconds), r.skipped ? " [skipped: non-finite]" : "");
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
