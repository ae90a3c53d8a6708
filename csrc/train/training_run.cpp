#include "fslam/train/training_run.h"

#include <ATen/ATen.h>
#include <torch/cuda.h>

#include <chrono>
#include <memory>
#include <optional>

#include "fslam/base/atomic_file.h"
#include "fslam/data/options_table.h"
#include "fslam/io/model_config.h"
#include "fslam/io/model_file.h"
#include "fslam/net/prior/prior_weights.h"
#include "fslam/train/options_table.h"
#include "fslam/train/training_folder.h"
#include "fslam/util/check.h"

namespace fslam::train {
namespace {

namespace fs = std::filesystem;

TrainBatch stack_clips(const std::vector<data::Clip>& clips) {
  std::vector<at::Tensor> images, poses, disps, intrinsics;
  for (const data::Clip& clip : clips) {
    images.push_back(clip.images);
    poses.push_back(clip.poses);
    disps.push_back(clip.disps);
    intrinsics.push_back(clip.intrinsics);
  }
  TrainBatch batch;
  batch.images = at::stack(images);
  batch.poses = at::stack(poses);
  batch.disps = at::stack(disps);
  batch.intrinsics = at::stack(intrinsics);
  batch.ii = clips.front().ii;
  batch.jj = clips.front().jj;
  return batch;
}

int64_t visible_cuda_devices() {
  return torch::cuda::is_available() ? static_cast<int64_t>(torch::cuda::device_count()) : 0;
}

void check_device_present(c10::Device device, int64_t cuda_devices) {
  FSLAM_CHECK(device.is_cpu() || device.is_cuda(), "train: runtime.device ", device.str(),
              " is neither the CPU nor a CUDA device");
  if (device.is_cpu()) return;
  FSLAM_CHECK(cuda_devices > 0, "train: runtime.device is ", device.str(),
              " but no CUDA device is present (use runtime.device=cpu)");
  FSLAM_CHECK(device.index() >= 0 && device.index() < cuda_devices, "train: runtime.device is ", device.str(),
              " but this machine has ", cuda_devices, " CUDA device(s)");
}

}  // namespace

void check_training_device(c10::Device device) {
  check_device_present(device, visible_cuda_devices());
}

c10::Device worker_training_device(const std::string& name, int64_t local_rank, int64_t world_size,
                                   int64_t cuda_devices) {
  const auto cuda = [](int64_t index) { return c10::Device(c10::kCUDA, static_cast<c10::DeviceIndex>(index)); };
  c10::Device device(c10::kCPU);
  if (name == "auto") {
    if (cuda_devices > 0) device = cuda(local_rank);
  } else if (name == "cuda") {
    device = cuda(local_rank);
  } else if (name != "cpu") {
    try {
      device = c10::Device(name);
    } catch (const c10::Error&) {
      throw Error("train: runtime.device '" + name + "' is not a device (use auto, cpu, cuda or cuda:N)");
    }
    if (device.is_cuda() && device.has_index() && world_size > 1) {
      const int64_t first = device.index();
      device = cuda(first + local_rank);
      FSLAM_CHECK(device.index() < cuda_devices, "train: runtime.device is ", name, ", so data-parallel worker ",
                  local_rank, " on this machine trains on ", device.str(), ", but this machine has ", cuda_devices,
                  " CUDA device(s) (use runtime.device=cuda: worker r on cuda:r)");
    }
  }
  check_device_present(device, cuda_devices);
  return device;
}

c10::Device training_device(const std::string& name, int64_t local_rank, int64_t world_size) {
  return worker_training_device(name, local_rank, world_size, visible_cuda_devices());
}

const util::OptionTable<TrainingRunOptions>& training_run_options_table() {
  using Run = TrainingRunOptions;
  static const util::OptionTable<Run> table = [] {
    using util::at_least;
    const auto trainer = [](Run& o) -> TrainerOptions& { return o.trainer; };
    const auto schedule = [](Run& o) -> OneCycleOptions& { return o.trainer.schedule; };
    const std::vector<std::pair<std::string, std::string>> schedule_keys = {{"train.steps", "total_steps"},
                                                                            {"train.lr", "max_lr"},
                                                                            {"train.pct_start", "pct_start"},
                                                                            {"train.anneal", "anneal"}};
    const std::vector<std::pair<std::string, std::string>> clip_keys = {
        {"data.frames", "frames"},
        {"data.height", "height"},
        {"data.width", "width"},
        {"data.min_flow", "min_flow"},
        {"data.max_flow", "max_flow"},
        {"data.augment", "augment"},
        {"data.normalize_by_quantile", "normalize_by_quantile"},
        {"data.still_probability", "still_probability"}};
    util::OptionTable<Run> t;
    t.add("train.data_root", &Run::data_root, "TartanAir layout (real TartanAir or `fslam synth` output)")
        .add("train.output", &Run::output_dir, "config.yaml, log.csv, checkpoints/")
        .add_renamed(schedule, one_cycle_options_table(), {schedule_keys[0]})
        .add("train.batch", &Run::batch, "clips per step (per worker)", at_least<int64_t>(1))
        .add_renamed(trainer, trainer_options_table(), {{"train.iterations", "iterations"}})
        .add_renamed(schedule, one_cycle_options_table(), {schedule_keys[1]})
        .add_renamed(trainer, trainer_options_table(),
                     {{"train.weight_decay", "weight_decay"},
                      {"train.optimizer", "optimizer"},
                      {"train.ddp_gradients", "ddp_gradients"},
                      {"train.amp", "amp"}})
        .add_renamed(schedule, one_cycle_options_table(), {schedule_keys[2], schedule_keys[3]})
        .add_renamed(trainer, trainer_options_table(),
                     {{"train.clip_norm", "clip_norm"},
                      {"train.gamma", "gamma"},
                      {"train.pose_weight", "pose_weight"},
                      {"train.residual_weight", "residual_weight"},
                      {"train.flow_weight", "flow_weight"},
                      {"train.target_weight", "target_weight"},
                      {"train.restart_probability", "restart_probability"}})
        .add_renamed_rules(schedule, one_cycle_options_table(), schedule_keys)
        .add("train.initial_weights", &Run::initial_weights,
             "start a fresh run from these weights (exported model or checkpoint) with a new optimiser and schedule; "
             "empty: random")
        .add("train.checkpoint_every", &Run::checkpoint_every, "steps between checkpoints", at_least<int64_t>(1))
        .add("train.log_every", &Run::log_every, "steps between progress lines and log.csv rows", at_least<int64_t>(1))
        .add("train.max_skipped_in_row", &Run::max_skipped_in_row,
             "stop after this many non-finite (skipped) steps in a row", at_least<int64_t>(1))
        .add("train.validate_every", &Run::validate_every, "steps between validations (0: never)", at_least<int64_t>(0))
        .add("train.validation_clips", &Run::validation_clips, "clips of the fixed validation set",
             at_least<int64_t>(1));
    io::add_model_section(t, &Run::model, &Run::prior_weights);
    t.add_renamed(&Run::clip, data::clip_options_table(), clip_keys)
        .add_renamed_rules(&Run::clip, data::clip_options_table(), clip_keys)
        .add_renamed(&Run::dataset, data::tartanair_options_table(), {{"data.depth_scale", "depth_scale"}})
        .add_renamed(&Run::loader, data::loader_options_table(),
                     {{"data.workers", "workers"}, {"data.queue", "queue_size"}});
    return t;
  }();
  return table;
}

// The table's keys first, so that a bad value is named by its config key; then every part's own table, which holds
// the fields a config does not set too.
void TrainingRunOptions::check_values() const {
  training_run_options_table().check(*this);
  model.check();
  trainer.check();
  dataset.check();
  clip.check();
  loader.check();
}

void TrainingRunOptions::check() const {
  check_values();
  FSLAM_CHECK(!data_root.empty(), "train: data root is empty (set train.data_root)");
  FSLAM_CHECK(!output_dir.empty(), "train: output directory is empty (set train.output)");
  check_training_device(device);
  FSLAM_CHECK(trainer.amp == MixedPrecision::kNone || device.is_cuda(), "train: train.amp '",
              mixed_precision_name(trainer.amp), "' is CUDA autocast, but runtime.device is ", device.str(),
              " (set train.amp=none on the CPU)");
  if (model.prior == net::PriorKind::kFoundationStereo) {
    FSLAM_CHECK(!prior_weights.empty(),
                "train: model.prior 'foundationstereo' needs model.prior_weights, which is unset (convert the official "
                "FoundationStereo checkpoint with tools/convert_foundationstereo.py and set model.prior_weights to "
                "its output; configs/train/tartanair_no_prior.yaml trains without the prior)");
    FSLAM_CHECK(fs::is_regular_file(prior_weights), "train: model.prior_weights '", prior_weights.string(),
                "' does not exist (make it with tools/convert_foundationstereo.py from the official checkpoint)");
  }
  FSLAM_CHECK(initial_weights.empty() || fs::is_regular_file(initial_weights), "train: train.initial_weights '",
              initial_weights.string(), "' does not exist (an exported model or a training checkpoint)");
}

TrainingRunSummary run_training(const TrainingRunOptions& options,
                                const std::function<void(const TrainingProgress&)>& on_progress,
                                const std::atomic<bool>* stop,
                                const std::function<void(int64_t, const ValidationReport&)>& on_validation) {
  options.check();
  const auto start_time = std::chrono::steady_clock::now();
  const bool writer = options.parallel == nullptr || options.parallel->rank() == 0;
  const TrainingFolder folder(options.output_dir);
  TrainingRunSummary summary;
  if (writer) {
    const fs::path checkpoints = folder.checkpoints();
    std::error_code error;
    fs::create_directories(checkpoints, error);
    FSLAM_CHECK(!error, "train: cannot create the checkpoint directory '", checkpoints.string(),
                "' (train.output): ", error.message());
    base::write_file_atomic(folder.config(), options.config_yaml);
    for (const fs::path& dir : {options.output_dir, checkpoints})
      summary.removed_temporaries += base::remove_abandoned_temporaries(dir);
  }

  // The initial weights follow runtime.seed, so that two runs of one config train identically.
  at::manual_seed(options.trainer.seed);
  net::HybridFlowNet model(options.model);
  if (model->prior_branch() != nullptr) net::prior::load_prior_weights(*model->prior_branch(), options.prior_weights);
  if (!options.resume && !options.initial_weights.empty()) io::load_weights_into(model, options.initial_weights);
  model->to(options.device);
  Trainer trainer(model, options.trainer, options.parallel);
  data::LoaderOptions loader_options = options.loader;
  if (options.parallel != nullptr) loader_options.rank = options.parallel->rank();
  if (options.resume) {
    const fs::path checkpoint = folder.latest_checkpoint();
    FSLAM_CHECK(!checkpoint.empty(), "train: --resume given but '", folder.checkpoints().string(),
                "' holds no checkpoint");
    loader_options.start_index = trainer.load_checkpoint(checkpoint);
    summary.last_checkpoint = checkpoint;
  }
  summary.start_step = trainer.step();
  const int64_t total = options.trainer.schedule.total_steps;

  auto dataset =
      std::make_shared<const data::TartanAirDataset>(options.data_root, data::Split::kTrain, options.dataset);
  data::ClipLoader loader(dataset, options.clip, loader_options);
  std::unique_ptr<Validator> validator;
  if (writer && options.validate_every > 0) {
    validator = std::make_unique<Validator>(
        std::make_shared<const data::TartanAirDataset>(options.data_root, data::Split::kValidation, options.dataset),
        options.clip, options.validation_clips, options.loader.seed);
  }
  auto validate = [&] {
    if (validator == nullptr) return;
    const ValidationReport report = validator->evaluate(trainer.model(), options.trainer.iterations);
    append_validation_log(folder.validation_log(), trainer.step(), report);
    if (on_validation) on_validation(trainer.step(), report);
  };
  if (trainer.step() == 0) validate();

  // One batch ahead: the next batch is taken from the loader (whose workers decode clips ahead of it) and its copy
  // to the device (pinned memory, non-blocking) is queued before the current step runs, so the step after finds
  // its batch there. A checkpoint's loader position counts the batches trained on, not the one ahead.
  struct StagedBatch {
    TrainBatch batch;
    int64_t loader_position = 0;  // after this batch's clips
  };
  auto stage_next = [&] {
    std::vector<data::Clip> clips;
    for (int64_t k = 0; k < options.batch; ++k) clips.push_back(loader.next());
    TrainBatch batch = stack_clips(clips);
    if (options.batch_hook) options.batch_hook(batch);
    return StagedBatch{batch_on_device(batch, options.device), loader.position()};
  };
  int64_t trained_position = loader.position();
  std::optional<StagedBatch> ahead;
  auto save = [&] {
    summary.last_checkpoint = folder.checkpoint(trainer.step());
    if (writer) trainer.save_checkpoint(summary.last_checkpoint, options.config_yaml, trained_position);
  };
  auto window_start = std::chrono::steady_clock::now();
  int64_t window_steps = 0;
  int64_t skipped_in_row = 0;
  while (trainer.step() < total) {
    bool stop_now = stop != nullptr && stop->load();
    // Every rank must leave the loop at the same step, or the others would wait in a collective forever.
    if (options.parallel != nullptr) stop_now = !options.parallel->all_ranks(!stop_now);
    if (stop_now) {
      summary.interrupted = true;
      break;
    }
    const StagedBatch current = ahead ? std::move(*ahead) : stage_next();
    ahead.reset();
    if (trainer.step() + 1 < total) ahead = stage_next();
    const StepReport report = trainer.train_step(current.batch);
    trained_position = current.loader_position;
    ++window_steps;
    skipped_in_row = report.skipped ? skipped_in_row + 1 : 0;
    if (writer && (report.step % options.log_every == 0 || report.step == total || report.skipped)) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - window_start).count();
      TrainingProgress progress;
      progress.report = report;
      progress.total_steps = total;
      progress.steps_per_second = elapsed > 0 ? window_steps / elapsed : 0;
      progress.eta_seconds = progress.steps_per_second > 0 ? (total - report.step) / progress.steps_per_second : 0;
      append_training_log(folder.log(), report, progress.steps_per_second);
      if (on_progress) on_progress(progress);
      window_start = std::chrono::steady_clock::now();
      window_steps = 0;
    }
    // The weights are those of the last finite step (skipped steps change nothing), so stopping loses no work.
    FSLAM_CHECK(skipped_in_row < options.max_skipped_in_row, "train: ", skipped_in_row,
                " steps in a row were skipped at step ", report.step, " (non-finite loss or gradient; ",
                trainer.skipped_steps(),
                " skipped in all); stopping as train.max_skipped_in_row = ", options.max_skipped_in_row,
                ". Lower train.lr or check the data; the last checkpoint is '", summary.last_checkpoint.string(), "'");
    if (options.validate_every > 0 && report.step % options.validate_every == 0) validate();
    if (report.step % options.checkpoint_every == 0) save();
  }
  if (summary.last_checkpoint != folder.checkpoint(trainer.step())) save();
  if (!summary.interrupted && options.validate_every > 0 && trainer.step() % options.validate_every != 0) validate();
  summary.end_step = trainer.step();
  summary.skipped_steps = trainer.skipped_steps();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return summary;
}

}  // namespace fslam::train
