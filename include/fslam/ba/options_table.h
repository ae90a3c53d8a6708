// The option tables of the BA layer (util/option_table.h): one key per field, named as the field, with its
// constraint and doc. BaOptions::check() and ReliabilityOptions::check() validate through them; each config site
// nests them (or the keys it exposes) under its own prefix (`frontend.ba`, `model.ba`, `model.reliability`).
#pragma once

#include "fslam/ba/options.h"
#include "fslam/ba/reliability.h"
#include "fslam/util/option_table.h"

namespace fslam::ba {

const util::OptionTable<BaOptions>& ba_options_table();
const util::OptionTable<ReliabilityOptions>& reliability_options_table();

}  // namespace fslam::ba
