// The `fslam slam` config states the checks of its structs: a value just outside each stated bound is refused with
// the key named, one just inside is accepted (support/option_table_probes.h).
#include <gtest/gtest.h>

#include "fslam/slam/classical_flow_source.h"
#include "fslam/slam/slam_config.h"
#include "option_table_probes.h"

namespace fslam::slam {
namespace {

using fslam::testing::expect_constraints_enforced;

TEST(OptionTables, TheSlamConfigStatesEveryCheckOfItsKeys) {
  // What `fslam slam` runs: the config's own check (slam_config_from), then the SLAM system, the reader and the
  // classical flow source check their options again.
  const auto validate = [](const SlamConfig& c) {
    slam_config_table().check(c);
    c.slam.check();
    c.input.check();
    classical_flow_options_table().check(c.classical, "classical");
  };
  EXPECT_GE(expect_constraints_enforced<SlamConfig>(slam_config_table(), validate), 30);
  EXPECT_GE(expect_constraints_enforced<SlamOptions>(slam_options_table(), [](const SlamOptions& o) { o.check(); }),
            25);
  EXPECT_GE(expect_constraints_enforced<data::ReaderOptions>(data::reader_options_table(),
                                                             [](const data::ReaderOptions& o) { o.check(); }),
            3);
}

}  // namespace
}  // namespace fslam::slam
