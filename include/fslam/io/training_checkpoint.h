// The training checkpoint's layout, in one place: written by the trainer (train/trainer.cpp, every
// checkpoint_every steps), read back by the trainer to resume and by the model loader (io/model_file.h: `fslam
// export`, `fslam slam --weights step_N.pt`). One torch::serialize archive holding
//   format_version      1 (kTrainingCheckpointVersion)
//   step, skipped_steps, loader_position        integers
//   config              the run's resolved YAML          prior   the model's net::prior_kind_name
//   optimizer_kind      "adamw" | "sgd"  (absent in checkpoints written before the optimiser was selectable)
//   amp_scale, amp_growth_tracker               the float16 loss scaler's state (absent before it existed)
//   model, optimizer    module and optimiser archives
#pragma once

#include <c10/core/Device.h>
#include <torch/serialize/input-archive.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace torch::serialize {
class OutputArchive;
}

namespace fslam::io {

inline constexpr int64_t kTrainingCheckpointVersion = 1;

struct TrainingCheckpointHeader {
  int64_t step = 0;
  int64_t skipped_steps = 0;    // steps the loss scaler skipped (non-finite gradients)
  int64_t loader_position = 0;  // clips the loader had handed out: where a resumed run continues
  std::string config_yaml;
  std::string prior;
  std::optional<std::string> optimizer_kind;
  std::optional<double> amp_scale;
  std::optional<int64_t> amp_growth_tracker;
};

// Writes the header and the two archives atomically (io/archive_file.h).
void write_training_checkpoint(const std::filesystem::path& path, const TrainingCheckpointHeader& header,
                               torch::serialize::OutputArchive& model, torch::serialize::OutputArchive& optimizer);

struct TrainingCheckpoint {
  TrainingCheckpointHeader header;
  torch::serialize::InputArchive model, optimizer;
};

// Loads a checkpoint with its tensors on `device`, whatever device wrote them. Throws fslam::Error naming the file
// when it is missing, truncated, not a checkpoint, of another format version, or lacks an entry.
TrainingCheckpoint read_training_checkpoint(const std::filesystem::path& path, c10::Device device);

// The header of a checkpoint already opened as `archive` (the model loader tells the file kinds apart first), and
// its model archive. Throws like read_training_checkpoint.
TrainingCheckpointHeader read_training_checkpoint_header(torch::serialize::InputArchive& archive,
                                                         const std::filesystem::path& path);
torch::serialize::InputArchive read_training_checkpoint_model(torch::serialize::InputArchive& archive,
                                                              const std::filesystem::path& path);

}  // namespace fslam::io
