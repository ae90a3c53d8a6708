// A training run's folder (train.output), defined once: its files' names, and log.csv and validation.csv with their
// columns, writers (train/training_run.cpp) and reader (`fslam plot-training`):
//   config.yaml                    the resolved config of the run
//   log.csv                        a row per train.log_every steps (kTrainingLogHeader)
//   validation.csv                 a row per validation (kValidationLogHeader)
//   checkpoints/step_NNNNNNNN.pt   Trainer::save_checkpoint (io/training_checkpoint.h)
//   training_curves.png            `fslam plot-training`
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fslam/train/trainer.h"
#include "fslam/train/validation.h"

namespace fslam::train {

class TrainingFolder {
 public:
  explicit TrainingFolder(std::filesystem::path dir) : dir_(std::move(dir)) {}

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path config() const { return dir_ / "config.yaml"; }
  std::filesystem::path log() const { return dir_ / "log.csv"; }
  std::filesystem::path validation_log() const { return dir_ / "validation.csv"; }
  std::filesystem::path curves_plot() const { return dir_ / "training_curves.png"; }
  std::filesystem::path checkpoints() const { return dir_ / "checkpoints"; }
  std::filesystem::path checkpoint(int64_t step) const;  // checkpoints/step_NNNNNNNN.pt
  // The newest checkpoints/step_*.pt, or an empty path when there is none.
  std::filesystem::path latest_checkpoint() const;

 private:
  std::filesystem::path dir_;
};

// The columns that `fslam plot-training` draws, by their names in both logs.
namespace log_column {
inline constexpr const char* kStep = "step";
inline constexpr const char* kLoss = "loss";
inline constexpr const char* kRotationError = "rotation_error_deg";
inline constexpr const char* kTranslationError = "translation_error";
inline constexpr const char* kFlowEpe = "flow_epe";
}  // namespace log_column

// The header rows (without the newline).
extern const char* const kTrainingLogHeader;    // step,loss,pose_loss,...,steps_per_second
extern const char* const kValidationLogHeader;  // step,clips,rotation_error_deg,...,seconds

// Append one row (and the header to a new file). Throws fslam::Error naming the file when it cannot be written.
void append_training_log(const std::filesystem::path& path, const StepReport& report, double steps_per_second);
void append_validation_log(const std::filesystem::path& path, int64_t step, const ValidationReport& report);

// A log's columns by their header's names. Throws fslam::Error naming the file (and the line) when it cannot be
// read, is empty, or a row is short or holds a field that is not a number.
std::map<std::string, std::vector<double>> read_log_columns(const std::filesystem::path& path);

}  // namespace fslam::train
