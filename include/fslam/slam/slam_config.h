// The `fslam slam` config schema (configs/slam/*.yaml) and its mapping onto SlamOptions and the reader options.
#pragma once

#include "fslam/data/sequence.h"
#include "fslam/io/config.h"
#include "fslam/slam/slam_options.h"

namespace fslam::slam {

// The defaults document (YAML): every key with its default and a comment.
const char* slam_config_defaults();
// Throws fslam::Error (via SlamOptions::Check) naming a bad value.
SlamOptions slam_options_from_config(const io::Config& config);
// input.{height,width,resize,crop,undistort_to,rectification,stride,start,max_frames}.
data::ReaderOptions reader_options_from_config(const io::Config& config);

}  // namespace fslam::slam
