// The `fslam slam` config (configs/slam/*.yaml): its schema, defaults and mapping all come from one option table
// (util/option_table.h) over SlamConfig, whose keys are the field paths: `input.*` the reader options (plus the
// calibration file), `slam.*` SlamOptions' own fields, `frontend.*`, `backend.*`, `filler.*` its parts, `oracle.*`,
// `classical.*` and `network.*` the flow sources'.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "fslam/data/sequence.h"
#include "fslam/io/config.h"
#include "fslam/slam/classical_pair_flow.h"
#include "fslam/slam/oracle_flow_source.h"
#include "fslam/slam/slam_options.h"
#include "fslam/util/option_table.h"

namespace fslam::slam {

// Everything a `fslam slam` config sets.
struct SlamConfig {
  data::ReaderOptions input = default_input();
  std::filesystem::path calibration;  // input.calibration: intrinsics of image folders and videos ("" = calibration.txt
                                      // inside)
  SlamOptions slam;
  OracleFlowOptions oracle;
  ClassicalFlowOptions classical;
  bool half_features = true;  // network.half_features: keyframe features in fp16 when the network runs on a GPU

  // The working resolution of DROID-SLAM's demo (384 x 512).
  static data::ReaderOptions default_input();
};

const util::OptionTable<SlamConfig>& slam_config_table();
// The defaults document (YAML): every key with its default and doc (slam_config_table().yaml()).
const std::string& slam_config_defaults();
// Keys of earlier versions, for errors that name their replacement (io::Config's renamed keys).
const std::vector<io::RenamedKey>& slam_renamed_keys();

// A resolved config (made with slam_config_defaults() in its schema) read and checked; throws fslam::Error naming
// the key of a bad value.
SlamConfig slam_config_from(const io::Config& config);
SlamOptions slam_options_from_config(const io::Config& config);
data::ReaderOptions reader_options_from_config(const io::Config& config);

}  // namespace fslam::slam
