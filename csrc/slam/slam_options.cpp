#include "fslam/slam/slam_options.h"

#include "fslam/ba/options_table.h"
#include "fslam/util/check.h"
#include "fslam/util/option_table.h"

namespace fslam::slam {
namespace {

using util::at_least;
using util::each;
using util::greater_than;
using util::in_range;

util::OptionTable<ProximityOptions> proximity_table() {
  util::OptionTable<ProximityOptions> t;
  t.add("radius", &ProximityOptions::radius, "edges to this many previous keyframes (+1), always", at_least(0))
      .add("nms", &ProximityOptions::nms, "an edge suppresses candidates this close (L1 in i, j)", at_least(0))
      .add("thresh", &ProximityOptions::thresh, "grid px: candidates below this frame distance", greater_than(0.0));
  return t;
}

util::OptionTable<FrontendOptions> frontend_table() {
  util::OptionTable<FrontendOptions> t;
  t.add("window", &FrontendOptions::window, "keyframes a new keyframe may connect to", at_least(2))
      .add_table("proximity", &FrontendOptions::proximity, proximity_table())
      .add("max_age", &FrontendOptions::max_age, "updates an edge lives before it becomes inactive", at_least(1))
      .add("max_edges", &FrontendOptions::max_edges, "the oldest edges go beyond this many", at_least(2))
      .add("iterations", &FrontendOptions::iterations, "updates after a new keyframe (DROID-SLAM's iters1)",
           at_least(1))
      .add("extra_iterations", &FrontendOptions::extra_iterations, "updates when the keyframe is kept (iters2)",
           at_least(0))
      .add("init_iterations", &FrontendOptions::init_iterations, "updates of each initialisation pass", at_least(1))
      .add("alt_corr", &FrontendOptions::alt_corr, "memory-efficient correlation in the frontend too")
      .add_table("ba", &FrontendOptions::ba, ba::ba_options_table(),
                 {"steps", "ep", "lm", "eta_factor", "use_geometry"});
  return t;
}

util::OptionTable<BackendOptions> backend_table() {
  util::OptionTable<BackendOptions> t;
  t.add_table("proximity", &BackendOptions::proximity, proximity_table())
      .add("edges_per_keyframe", &BackendOptions::edges_per_keyframe, "edge budget: this times the keyframes",
           at_least(2))
      .add("passes", &BackendOptions::passes, "updates of each global pass at the end ([] = no global BA)",
           each(at_least(1)))
      .add("every", &BackendOptions::every, "also one pass every N keyframes (0 = only at the end)", at_least(0))
      .add_table("ba", &BackendOptions::ba, ba::ba_options_table(),
                 {"steps", "ep", "lm", "eta_factor", "use_geometry"});
  return t;
}

util::OptionTable<FillerOptions> filler_table() {
  util::OptionTable<FillerOptions> t;
  t.add_enum("mode", &FillerOptions::mode,
             {{"auto", FillerMode::kAuto}, {"final", FillerMode::kFinal}, {"online", FillerMode::kOnline}},
             "final (after the global BA: DROID-SLAM) | online (live) | auto (final for a sequence)")
      .add("motion_only", &FillerOptions::motion_only, "keyframe depths fixed in the filler's BA (DROID-SLAM)")
      .add("from_next_keyframe", &FillerOptions::from_next_keyframe,
           "edges into each frame from the keyframe after it too (DROID-SLAM); false: from the one before only")
      .add("iterations", &FillerOptions::iterations, "updates per batch of non-keyframes", at_least(1))
      .add("max_pending", &FillerOptions::max_pending, "online: non-keyframes held before they are posed", at_least(1))
      .add_table("ba", &FillerOptions::ba, ba::ba_options_table(), {"steps", "ep", "lm", "eta_factor"});
  return t;
}

}  // namespace

const util::OptionTable<SlamOptions>& slam_options_table() {
  static const util::OptionTable<SlamOptions> table = [] {
    util::OptionTable<SlamOptions> t;
    t.add("slam.buffer", &SlamOptions::buffer, "keyframe capacity; a longer sequence stops and writes what it has",
          at_least(2))
        .add("slam.warmup", &SlamOptions::warmup, "keyframes before the initialisation", at_least(2))
        .add("slam.motion_thresh", &SlamOptions::motion_thresh, "grid px of mean flow that makes a new keyframe",
             greater_than(0.0))
        .add("slam.keyframe_thresh", &SlamOptions::keyframe_thresh,
             "grid px: a keyframe closer than twice this to its neighbours goes", at_least(0.0))
        .add("slam.beta", &SlamOptions::beta, "weight of full-motion flow in the frame distance", in_range(0.0, 1.0))
        .add("slam.depth_window", &SlamOptions::depth_window, "next keyframe's depth from this many keyframes",
             at_least(1))
        .add("slam.depth_quantile", &SlamOptions::depth_quantile, "the quantile of their inverse depths (median)",
             in_range(0.0, 1.0))
        .add("slam.motion_damping", &SlamOptions::motion_damping, "next pose: exp(damping * velocity) * newest",
             in_range(0.0, 1.0))
        .add("slam.track_stride", &SlamOptions::track_stride, "track every k-th frame, pose all (EuRoC: 2)",
             at_least(1))
        .add_table("frontend", &SlamOptions::frontend, frontend_table())
        .add_table("backend", &SlamOptions::backend, backend_table())
        .add_table("filler", &SlamOptions::filler, filler_table())
        .add_rule([](const SlamOptions& o, const auto& key) {
          return o.buffer >= o.warmup ? std::string()
                                      : key("slam.buffer") + " must be >= " + key("slam.warmup") + " (" +
                                            std::to_string(o.warmup) + "), got " + std::to_string(o.buffer);
        });
    return t;
  }();
  return table;
}

void SlamOptions::check() const {
  slam_options_table().check(*this);
}

FillerMode resolve_filler_mode(FillerMode mode, bool frames_readable_again, const std::string& input) {
  if (mode == FillerMode::kAuto) return frames_readable_again ? FillerMode::kFinal : FillerMode::kOnline;
  FSLAM_CHECK(mode != FillerMode::kFinal || frames_readable_again, input,
              ": filler.mode final reads the frames again after the global BA, which a live stream cannot; use "
              "filler.mode=online (or auto)");
  return mode;
}

}  // namespace fslam::slam
