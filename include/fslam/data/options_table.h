// The option tables of the training data (util/option_table.h): one key per field, named as the field, with its
// constraint and doc. The structs' check() validates through them; `fslam train`'s table takes their keys under
// DROID-SLAM's names (`data.frames`, `data.workers`; train/options_table.h).
#pragma once

#include "fslam/data/clip_loader.h"
#include "fslam/data/tartanair_dataset.h"
#include "fslam/util/option_table.h"

namespace fslam::data {

const util::OptionTable<TartanAirOptions>& tartanair_options_table();
const util::OptionTable<ClipOptions>& clip_options_table();
const util::OptionTable<LoaderOptions>& loader_options_table();

}  // namespace fslam::data
