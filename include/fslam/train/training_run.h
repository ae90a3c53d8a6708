// A whole training run: data loading, optimiser steps, progress, the CSV log and periodic atomic checkpoints, with
// resumption from the newest checkpoint (what `fslam train` runs; DESIGN.md §4 train/).
//
// Output directory layout:
//   config.yaml                      the resolved config of the run
//   log.csv                          one row per logged step (step, losses, errors, lr, runs, steps/s)
//   checkpoints/step_00001000.pt     model + optimiser + step + loader position + config (Trainer::save_checkpoint)
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>

#include "fslam/data/clip_loader.h"
#include "fslam/data/tartanair_dataset.h"
#include "fslam/net/hybrid_flow_net.h"
#include "fslam/train/trainer.h"

namespace fslam::train {

struct TrainingRunOptions {
  std::filesystem::path data_root;   // TartanAir layout (real or `fslam synth`)
  std::filesystem::path output_dir;
  int64_t batch = 1;                 // clips per optimiser step (≥ 1)
  int64_t checkpoint_every = 1000;   // steps between checkpoints (≥ 1); one is also written at the end
  int64_t log_every = 10;            // steps between progress reports and CSV rows (≥ 1)
  bool resume = false;               // continue from the newest checkpoint in output_dir/checkpoints
  std::string config_yaml;           // the resolved config, stored with every checkpoint
  // Weight file of the frozen prior (tools/convert_foundationstereo.py); required with prior: foundationstereo.
  std::filesystem::path prior_weights;
  net::HybridFlowNetOptions model;
  TrainerOptions trainer;            // trainer.schedule.total_steps is the run's length
  data::TartanAirOptions dataset;
  data::ClipOptions clip;
  data::LoaderOptions loader;        // start_index is set from the checkpoint on resume
  void Check() const;
};

struct TrainingProgress {
  StepReport report;
  int64_t total_steps = 0;
  double steps_per_second = 0;
  double eta_seconds = 0;
};

struct TrainingRunSummary {
  int64_t start_step = 0, end_step = 0;
  int64_t skipped_steps = 0;
  bool interrupted = false;              // stopped by `stop` before total_steps
  std::filesystem::path last_checkpoint;
  double seconds = 0;
};

// Runs until total_steps, or until *stop becomes true (then checkpoints and returns). `on_progress` is called every
// log_every steps.
TrainingRunSummary run_training(const TrainingRunOptions& options,
                                const std::function<void(const TrainingProgress&)>& on_progress = {},
                                const std::atomic<bool>* stop = nullptr);

// The newest checkpoints/step_*.pt under `output_dir`, or an empty path.
std::filesystem::path latest_checkpoint(const std::filesystem::path& output_dir);

}  // namespace fslam::train
