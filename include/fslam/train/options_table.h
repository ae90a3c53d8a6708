// The option tables of the training layer (util/option_table.h). The trainer's, its schedule's and the gradient
// scaler's have one key per field, named as the field; the structs' check() validates through them.
// training_run_options_table() is `fslam train`'s config: the train.*, model.* and data.* keys over
// TrainingRunOptions. Its train and data keys are DROID-SLAM train.py's vocabulary (lr, steps, ...) rather than field
// paths (trainer.schedule.max_lr): the table is the declared mapping (`fslam config --describe` prints it), and each
// renamed key keeps the constraint and doc of the field's own table.
#pragma once

#include "fslam/train/gradient_scaler.h"
#include "fslam/train/one_cycle.h"
#include "fslam/train/trainer.h"
#include "fslam/train/training_run.h"
#include "fslam/util/option_table.h"

namespace fslam::train {

const util::OptionTable<OneCycleOptions>& one_cycle_options_table();
const util::OptionTable<TrainerOptions>& trainer_options_table();
const util::OptionTable<GradientScalerOptions>& gradient_scaler_options_table();
const util::OptionTable<TrainingRunOptions>& training_run_options_table();

}  // namespace fslam::train
