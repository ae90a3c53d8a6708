#include "fslam/slam/slam_config.h"

#include "fslam/slam/classical_flow_source.h"

namespace fslam::slam {

data::ReaderOptions SlamConfig::default_input() {
  data::ReaderOptions input;
  input.height = 384;
  input.width = 512;
  return input;
}

const util::OptionTable<SlamConfig>& slam_config_table() {
  static const util::OptionTable<SlamConfig> table = [] {
    util::OptionTable<SlamConfig> t;
    t.add_table("input", &SlamConfig::input, data::reader_options_table(),
                {"height", "width", "resize", "crop_y", "crop_x", "undistort_to", "rectification", "stride", "start",
                 "max_frames", "max_time_diff", "fps"})
        .add("input.calibration", &SlamConfig::calibration,
             "intrinsics file of image folders and videos (\"\" = calibration.txt inside)")
        .add_table("", &SlamConfig::slam, slam_options_table())
        .add(
            "oracle.fallback_depth", [](SlamConfig& c) -> double& { return c.oracle.fallback_depth; },
            "m assumed where a posed frame has no ground-truth depth (0 = weight 0)", util::at_least(0.0))
        .add_table("classical", &SlamConfig::classical, classical_flow_options_table())
        .add("network.half_features", &SlamConfig::half_features, "keyframe features in fp16 on a GPU");
    return t;
  }();
  return table;
}

const std::string& slam_config_defaults() {
  static const std::string defaults = slam_config_table().yaml();
  return defaults;
}

const std::vector<io::RenamedKey>& slam_renamed_keys() {
  static const std::vector<io::RenamedKey> renamed = [] {
    std::vector<io::RenamedKey> r{{"input.crop", "input.crop_y and input.crop_x"},
                                  {"motion_filter.thresh", "slam.motion_thresh"}};
    for (const std::string site : {"frontend", "backend", "filler"}) {
      for (const std::string key : {"steps", "ep", "lm", "eta_factor"})
        r.push_back({site + ".ba_" + key, site + ".ba." + key});
    }
    for (const std::string site : {"frontend", "backend"}) {
      for (const std::string key : {"radius", "nms", "thresh"})
        r.push_back({site + "." + key, site + ".proximity." + key});
    }
    r.push_back({"frontend.geometry", "frontend.ba.use_geometry"});
    r.push_back({"backend.geometry", "backend.ba.use_geometry"});
    return r;
  }();
  return renamed;
}

SlamConfig slam_config_from(const io::Config& config) {
  return slam_config_table().read(config);
}

SlamOptions slam_options_from_config(const io::Config& config) {
  return slam_config_from(config).slam;
}

data::ReaderOptions reader_options_from_config(const io::Config& config) {
  return slam_config_from(config).input;
}

}  // namespace fslam::slam
