// The option table of corr::CorrOptions (util/option_table.h): one key per field, with its constraint and doc.
// CorrOptions::check() validates through it; the model section nests it under `model.corr`.
#pragma once

#include <cstdint>

#include "fslam/corr/corr_options.h"
#include "fslam/util/option_table.h"

namespace fslam::corr {

// A network is built from these before any weight is read (a model file's config): bounded, so that a bad file is an
// error rather than an allocation of (2r + 1)^2 channels per level, or a pyramid deeper than any image.
inline constexpr int64_t kMaxCorrRadius = 16, kMaxCorrLevels = 16;

const util::OptionTable<CorrOptions>& corr_options_table();

}  // namespace fslam::corr
