// The oracle check at full length: 300 frames (a 240-frame loop closing on itself, then 60 frames of pure
// rotation): Sim(3) ATE below 0.01 % of the path (the bound for exact flow), every frame posed, a sensible
// keyframe count, no NaN.
#include <gtest/gtest.h>

#include "oracle_run.h"

namespace fslam::slam {
namespace {

// Both filler modes: final (after the global BA, DROID-SLAM's; what `fslam slam` uses on a sequence) and online.
class SlamOracleLong : public ::testing::TestWithParam<FillerMode> {};

TEST_P(SlamOracleLong, ThreeHundredFramesWithALoopAndPureRotation) {
  testing::LoopPathOptions path;
  path.loop_frames = 240;
  path.rotation_frames = 60;
  path.radius = 0.5;
  SlamOptions options = testing::small_grid_options();
  options.filler.mode = GetParam();
  const testing::OracleRun run = testing::run_oracle(path, options);
  const SlamResult& r = run.result;
  ASSERT_TRUE(r.complete) << r.stats.message;
  ASSERT_EQ(r.frames.size(), 300u);
  for (const FramePose& p : r.frames) ASSERT_TRUE(at::isfinite(p.cam_from_world).all().item<bool>());
  EXPECT_GE(r.stats.keyframes, 20);
  EXPECT_LE(r.stats.keyframes, 150);
  const testing::AteSummary ate = testing::sim3_ate(r.frames, run.truth);
  std::printf("300-frame oracle (filler %s): ATE %.2e m, path %.3f m (%.5f %%), %lld keyframes, %.1f s\n",
              GetParam() == FillerMode::kFinal ? "final" : "online", ate.rmse, ate.path_length,
              100 * ate.rmse / ate.path_length, static_cast<long long>(r.stats.keyframes), r.stats.seconds);
  EXPECT_LT(ate.rmse, 1e-4 * ate.path_length);
}

INSTANTIATE_TEST_SUITE_P(FillerModes, SlamOracleLong, ::testing::Values(FillerMode::kFinal, FillerMode::kOnline),
                         [](const ::testing::TestParamInfo<FillerMode>& info) {
                           return info.param == FillerMode::kFinal ? "Final" : "Online";
                         });

}  // namespace
}  // namespace fslam::slam
