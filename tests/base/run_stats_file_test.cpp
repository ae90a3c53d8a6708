#include "fslam/base/run_stats_file.h"

#include <gtest/gtest.h>

#include "base_test_support.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

using testing::make_temp_dir;
using testing::write_file;
namespace fs = std::filesystem;

TEST(RunStats, EveryKeyIsReadBackAsWritten) {
  const fs::path dir = make_temp_dir("run_stats");
  RunStats written;
  written.flow_source = "oracle \"ground truth\"";
  written.frames = 798;
  written.keyframes = 62;
  written.removed_keyframes = 9;
  written.edges = 310;
  written.seconds = 40;
  written.times = {9.5, 20.25, 8, 2.25};
  written.peak_rss_bytes = 1073741824;
  written.peak_cuda_bytes = -1;
  written.host_syncs = 17;
  written.message = "keyframe buffer full\nstopped";
  write_run_stats(dir / "stats.json", written);
  const RunStatsFile read = read_run_stats(dir / "stats.json");
  const RunStats& r = read.stats;
  EXPECT_EQ(r.flow_source, written.flow_source);
  EXPECT_EQ(r.frames, 798);
  EXPECT_EQ(r.keyframes, 62);
  EXPECT_EQ(r.removed_keyframes, 9);
  EXPECT_EQ(r.edges, 310);
  EXPECT_EQ(r.seconds, 40);
  EXPECT_EQ(r.times.motion_filter, 9.5);
  EXPECT_EQ(r.times.frontend, 20.25);
  EXPECT_EQ(r.times.backend, 8);
  EXPECT_EQ(r.times.filler, 2.25);
  EXPECT_EQ(r.peak_rss_bytes, 1073741824);
  EXPECT_EQ(r.peak_cuda_bytes, -1);
  EXPECT_EQ(r.host_syncs, 17);
  EXPECT_EQ(r.message, written.message);
  ASSERT_TRUE(read.fps.has_value());
  EXPECT_EQ(*read.fps, 19.95);  // 798 / 40, written with 6 significant digits
  for (const char* key : {"flow_source", "frames", "keyframes", "removed_keyframes", "edges", "seconds", "fps",
                          "stages", "peak_rss_bytes", "peak_cuda_bytes", "host_syncs", "message"}) {
    EXPECT_TRUE(read.has(key)) << key;
  }
  fs::remove_all(dir);
}

TEST(RunStats, OtherToolsFilesMayHoldASubset) {
  const fs::path dir = make_temp_dir("run_stats_subset");
  write_file(dir / "stats.json", "{\"frames\": 120, \"keyframes\": 31, \"fps\": 17.5, \"memory_mb\": 900}\n");
  const RunStatsFile s = read_run_stats(dir / "stats.json");
  EXPECT_EQ(s.stats.frames, 120);
  EXPECT_EQ(s.stats.keyframes, 31);
  EXPECT_EQ(s.fps, 17.5);
  EXPECT_TRUE(s.has("frames"));
  EXPECT_FALSE(s.has("seconds"));
  EXPECT_FALSE(s.has("memory_mb"));  // outside the schema: ignored
  write_file(dir / "partial.json", "{\"fps\": 3}\n");
  EXPECT_FALSE(read_run_stats(dir / "partial.json").has("frames"));
  fs::remove_all(dir);
}

TEST(RunStats, BadFilesAreErrorsNamingFileAndKey) {
  const fs::path dir = make_temp_dir("run_stats_bad");
  const std::pair<const char*, const char*> cases[] = {
      {"text.json", "{\"fps\": \"fast\"}"},
      {"broken.json", "{\"fps\": \n"},
      {"array.json", "[1, 2]"},
      {"negative.json", "{\"frames\": -3}"},
      {"fraction.json", "{\"keyframes\": 2.5}"},
      {"stages.json", "{\"stages\": {\"frontend\": 3}}"},
      {"message.json", "{\"message\": 7}"},
      {"cuda.json", "{\"peak_cuda_bytes\": -2}"},
  };
  for (const auto& [name, text] : cases) {
    write_file(dir / name, text);
    try {
      read_run_stats(dir / name);
      ADD_FAILURE() << name << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(read_run_stats(dir / "none.json"), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fslam::base
