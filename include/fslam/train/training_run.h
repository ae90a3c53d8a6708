// A whole training run: data loading, optimiser steps, progress, the CSV log and periodic atomic checkpoints, with
// resumption from the newest checkpoint (what `fslam train` runs; DESIGN.md §4 train/). Data-parallel
// (options.parallel): every rank runs this with its own clips (the loader's rank); only rank 0 writes files, validates
// and reports progress; all ranks resume from the same newest checkpoint (output_dir must be visible to every rank).
//
// Output directory layout:
//   config.yaml                      the resolved config of the run
//   log.csv                          one row per logged step (step, losses, errors, lr, runs, steps/s)
//   validation.csv                   one row per validation (step, clips, rotation/translation error, flow EPE)
//   checkpoints/step_00001000.pt     model + optimiser + step + loader position + config (Trainer::save_checkpoint)
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>

#include "fslam/data/clip_loader.h"
#include "fslam/data/tartanair_dataset.h"
#include "fslam/net/hybrid_flow_net.h"
#include "fslam/train/distributed.h"
#include "fslam/train/trainer.h"
#include "fslam/train/validation.h"

namespace fslam::train {

struct TrainingRunOptions {
  std::filesystem::path data_root;  // TartanAir layout (real or `fslam synth`)
  std::filesystem::path output_dir = "runs/train";
  int64_t batch = 1;                // clips per optimiser step (≥ 1)
  int64_t checkpoint_every = 1000;  // steps between checkpoints (≥ 1); one is also written at the end
  int64_t log_every = 10;           // steps between progress reports and CSV rows (≥ 1)
  bool resume = false;              // continue from the newest checkpoint in output_dir/checkpoints
  // Weights a fresh run starts from instead of random ones (an exported model or a training checkpoint whose network
  // matches model:), with a fresh optimiser and schedule at step 0. Not read on --resume: the checkpoint holds them.
  std::filesystem::path initial_weights;
  // Training stops with an error after this many skipped (non-finite) steps in a row (≥ 1).
  int64_t max_skipped_in_row = 20;
  // Validation on the dataset's validation sequences every this many steps and at step 0 of a fresh run (0: never).
  int64_t validate_every = 0;
  int64_t validation_clips = 8;  // clips of the fixed validation set (≥ 1)
  // Where the model, the optimiser state, the batches and the losses live (runtime.device); clips are prepared on
  // CPU worker threads and copied over (batch_on_device). A CUDA device must be present.
  c10::Device device = c10::Device(c10::kCPU);
  std::shared_ptr<DataParallel> parallel;       // data-parallel group, or nullptr for a single process
  std::function<void(TrainBatch&)> batch_hook;  // applied to every batch before its step (tests: corrupt data)
  std::string config_yaml;                      // the resolved config, stored with every checkpoint
  // Weight file of the frozen prior (tools/convert_foundationstereo.py); required with prior: foundationstereo.
  std::filesystem::path prior_weights;
  net::HybridFlowNetOptions model;
  TrainerOptions trainer;  // trainer.schedule.total_steps is the run's length
  data::TartanAirOptions dataset;
  data::ClipOptions clip;
  data::LoaderOptions loader;  // start_index is set from the checkpoint on resume
  // The values alone (what `fslam config` validates); check() adds what a run needs of its machine: the data and
  // output paths set, the device present, the prior's weight file.
  void check_values() const;
  void check() const;
};

// The device that worker `local_rank` (its rank on this machine) of `world_size` data-parallel workers trains on, from
// runtime.device `name`, with `cuda_devices` GPUs visible: "auto" is CUDA device `local_rank` when a GPU is present,
// else the CPU; "cpu"; "cuda" is device `local_rank` (one GPU per worker on a machine); "cuda:N" is device N for a
// single process and device N + `local_rank` for a data-parallel worker (`--nproc` starts every worker with the same
// config: the machine's workers take consecutive GPUs from N, one machine's single worker takes N). Throws
// fslam::Error naming runtime.device when it is not a device or that device is not present.
c10::Device worker_training_device(const std::string& name, int64_t local_rank, int64_t world_size,
                                   int64_t cuda_devices);
// worker_training_device with the GPUs this process sees.
c10::Device training_device(const std::string& name, int64_t local_rank, int64_t world_size);
void check_training_device(c10::Device device);

struct TrainingProgress {
  StepReport report;
  int64_t total_steps = 0;
  double steps_per_second = 0;
  double eta_seconds = 0;
};

struct TrainingRunSummary {
  int64_t start_step = 0, end_step = 0;
  int64_t skipped_steps = 0;
  bool interrupted = false;  // stopped by `stop` before total_steps
  std::filesystem::path last_checkpoint;
  int64_t removed_temporaries = 0;  // of writes that a killed run left (partial checkpoints, config.yaml)
  double seconds = 0;
};

// Runs until total_steps, or until *stop becomes true on any rank (then checkpoints and returns). `on_progress` is
// called every log_every steps, `on_validation` after each validation (rank 0 only). Throws fslam::Error after
// max_skipped_in_row skipped steps in a row.
TrainingRunSummary run_training(const TrainingRunOptions& options,
                                const std::function<void(const TrainingProgress&)>& on_progress = {},
                                const std::atomic<bool>* stop = nullptr,
                                const std::function<void(int64_t, const ValidationReport&)>& on_validation = {});

}  // namespace fslam::train
