// Runs the SLAM system with the oracle flow source on a rendered loop-and-rotation sequence.
#pragma once

#include <ATen/Parallel.h>

#include <memory>

#include "fslam/slam/oracle_flow_source.h"
#include "synthetic_sequence.h"

namespace fslam::slam::testing {

struct OracleRun {
  SlamResult result;
  std::vector<base::Rigid3d> truth;
  int64_t frames_fed = 0;
};

// Options for the small test grids: thresholds scaled from DROID-SLAM's 48×64 grid to the test's.
inline SlamOptions small_grid_options() {
  SlamOptions o;
  o.buffer = 128;
  o.warmup = 6;
  o.motion_thresh = 0.6;
  o.keyframe_thresh = 0.5;
  o.frontend.proximity.thresh = 6.0;
  o.frontend.window = 16;
  o.backend.proximity.thresh = 8.0;
  return o;
}

// source: the oracle's flow source (nullptr: a new OracleFlowSource).
inline OracleRun run_oracle(const LoopPathOptions& path, const SlamOptions& options, uint64_t seed = 3,
                            std::shared_ptr<FlowSource> source = nullptr) {
  // One intra-op thread: the problems are small, and on a loaded machine thread barriers dominate.
  at::set_num_threads(1);
  data::SynthOptions s = scene_options(path);
  s.seed = seed;
  const data::SynthScene scene(s, 0);
  OracleRun run;
  run.truth = loop_path(scene, path);
  SlamSystem system(options, source != nullptr ? source : std::make_shared<OracleFlowSource>(), path.height,
                    path.width);
  for (size_t f = 0; f < run.truth.size(); ++f) {
    ++run.frames_fed;
    if (!system.track(render_frame(scene, s, run.truth[f], static_cast<int64_t>(f)))) break;
  }
  // filler.mode final reads the frames again: rendered again here.
  run.result = system.finish([&](int64_t index) { return render_frame(scene, s, run.truth.at(index), index); });
  return run;
}

}  // namespace fslam::slam::testing
