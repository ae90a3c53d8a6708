// The option table of ba::BaOptions (util/option_table.h): one key per field, named as the field, with its
// constraint and doc. BaOptions::check() validates through it; each config site nests it (or the keys it exposes)
// under its own prefix (`frontend.ba`, `model.ba`).
#pragma once

#include "fslam/ba/options.h"
#include "fslam/util/option_table.h"

namespace fslam::ba {

const util::OptionTable<BaOptions>& ba_options_table();

}  // namespace fslam::ba
