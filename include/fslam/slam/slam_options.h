// Options of the online SLAM driver (DESIGN.md §4 slam/, §7 "Online SLAM"); configs/slam/*.yaml map onto them 1:1
// (slam_options_table, slam_config.h). Distances and thresholds are in pixels of the 1/8 SLAM grid. Defaults are
// DROID-SLAM's demo settings where the paper is silent.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fslam/ba/options.h"

namespace fslam::util {
template <typename Options>
class OptionTable;
}  // namespace fslam::util

namespace fslam::slam {

// BA options of an inference call site: the fused CPU implementation with DROID-SLAM's damping for that site.
inline ba::BaOptions inference_ba_options(double ep, double lm, double eta_factor) {
  ba::BaOptions o;
  o.ep = ep;
  o.lm = lm;
  o.eta_factor = eta_factor;
  o.implementation = ba::Implementation::kFused;
  return o;
}

// How candidate edges are chosen among keyframes (DROID-SLAM's proximity factors).
struct ProximityOptions {
  // Edges (i, j) and (j, i) with |i − j| ≤ radius are always added. ≥ 0.
  int64_t radius = 2;
  // Non-maximum suppression: an edge suppresses candidates within this L1 distance of (i, j). ≥ 0.
  int64_t nms = 1;
  // Candidates with an induced-flow distance above this are not added (grid px). > 0.
  double thresh = 16.0;
};

struct FrontendOptions {
  int64_t window = 25;  // keyframes the new keyframe may connect to (≥ 2)
  ProximityOptions proximity;
  int64_t max_age = 20;          // edges older than this many updates become inactive (≥ 1; DROID-SLAM's 20)
  int64_t max_edges = 48;        // the oldest edges go when a new keyframe would exceed this (≥ 2)
  int64_t iterations = 3;        // updates after adding a keyframe (DROID-SLAM's iters1)
  int64_t extra_iterations = 2;  // updates when the keyframe before the previous one is kept (iters2)
  int64_t init_iterations = 8;   // updates in each of the two passes of the initialisation
  // Use the memory-efficient correlation (AltCorrBlock) in the frontend too (the backend always does).
  bool alt_corr = false;
  ba::BaOptions ba = inference_ba_options(0.1, 1e-4, 0.2);  // fixed_poses is set per window
};

struct BackendOptions {
  ProximityOptions proximity{2, 3, 22.0};
  int64_t edges_per_keyframe = 16;     // edge budget: this times the keyframe count (≥ 2)
  std::vector<int64_t> passes{7, 12};  // updates of each global pass at the end (each ≥ 1; empty: no backend)
  int64_t every = 0;                   // also run one pass of passes.back() updates every `every` keyframes (0: never)
  ba::BaOptions ba = inference_ba_options(1e-2, 1e-5, 0.2);
};

// When the non-keyframes are posed. kFinal: after the global BA, each frame read again from the input (DROID-SLAM
// trajectory_filler.py, run after the backend on the whole image stream); needs an input that can be read again.
// kOnline: in batches during the run, against the map of the moment (live input). kAuto: resolve_filler_mode.
enum class FillerMode { kAuto, kFinal, kOnline };

// The one meaning of filler.mode auto: final where every frame can be read again after the run (a dataset
// sequence, or the frames Python's fslam.Slam keeps), online where not (a live stream; SlamSystem alone, which is
// given a reader only at finish()). kFinal without `frames_readable_again` throws fslam::Error naming `input`.
FillerMode resolve_filler_mode(FillerMode mode, bool frames_readable_again, const std::string& input = "the input");

struct FillerOptions {
  FillerMode mode = FillerMode::kAuto;
  // DROID-SLAM's rule: the keyframes' depths are constants of the filler's BA. false: the filler's BA also adjusts
  // them (locally; the map keeps its own), which fits the frames better where the map's depths are poor.
  bool motion_only = true;
  // DROID-SLAM's rule: each frame has edges from the keyframes before and after it. false: from the one before only
  // (the one after still gives the frame's starting pose), which halves the flows the filler needs.
  bool from_next_keyframe = true;
  int64_t iterations = 6;    // updates per batch of non-keyframes
  int64_t max_pending = 64;  // non-keyframes held before they are posed against the last keyframe alone (≥ 1)
  ba::BaOptions ba = inference_ba_options(0.1, 1e-4, 0.2);
};

struct SlamOptions {
  int64_t buffer = 512;          // keyframe capacity (≥ warmup); a longer sequence stops with a message
  int64_t warmup = 8;            // keyframes collected before the initialisation (≥ 2)
  double motion_thresh = 2.4;    // mean flow magnitude against the last keyframe that makes a keyframe (> 0)
  double keyframe_thresh = 4.0;  // a keyframe whose neighbours are closer than 2× this is removed (≥ 0)
  double beta = 0.3;             // weight of the full-motion flow in the frame distance ([0, 1])
  // The next keyframe's initial state (DROID-SLAM droid_frontend.py _init_next_state): inverse depth the
  // `depth_quantile` of the `depth_window` keyframes before the newest one; pose exp(motion_damping·v)·T_newest with
  // v = log(T_newest·T_previous⁻¹) (0: the newest keyframe's pose).
  int64_t depth_window = 2;     // ≥ 1
  double depth_quantile = 0.5;  // [0, 1]
  double motion_damping = 0.0;  // [0, 1]
  // Track every track_stride-th frame of a sequence and pose all of them (DROID-SLAM's EuRoC protocol: track [::2],
  // fill and evaluate every frame); the others are posed by the final filler only (filler.mode final). ≥ 1.
  int64_t track_stride = 1;
  FrontendOptions frontend;
  BackendOptions backend;
  FillerOptions filler;

  // Throws fslam::Error naming the config key, its value and the constraint when the options are not usable
  // (slam_options_table).
  void check() const;
};

// The option table of SlamOptions (util/option_table.h), keyed as `fslam slam`'s config: SlamOptions' own fields
// under `slam.`, its parts at the top level (`frontend.window`, `frontend.proximity.radius`, `frontend.ba.ep`, ...).
// The BA keys are those a config sets (steps, ep, lm, eta_factor, and use_geometry where the site may use it); the
// call sites set the others.
const util::OptionTable<SlamOptions>& slam_options_table();

}  // namespace fslam::slam
