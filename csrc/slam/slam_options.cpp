#include "fslam/slam/slam_options.h"

#include <sstream>

#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

std::string validate_proximity(const ProximityOptions& p, const std::string& prefix) {
  std::ostringstream out;
  if (p.radius < 0)
    out << prefix << ".radius must be >= 0, got " << p.radius;
  else if (p.nms < 0)
    out << prefix << ".nms must be >= 0, got " << p.nms;
  else if (!(p.thresh > 0))
    out << prefix << ".thresh must be > 0, got " << p.thresh;
  return out.str();
}

std::string validate_ba(const ba::BaOptions& options, const std::string& prefix) {
  try {
    options.check();
  } catch (const Error& e) {
    return prefix + ": " + e.what();
  }
  return "";
}

}  // namespace

FillerMode parse_filler_mode(const std::string& name) {
  if (name == "auto") return FillerMode::kAuto;
  if (name == "final") return FillerMode::kFinal;
  if (name == "online") return FillerMode::kOnline;
  throw Error("unknown filler mode '" + name + "' (filler.mode: use auto, final or online)");
}

void SlamOptions::check() const {
  const std::string message = [&]() -> std::string {
    std::ostringstream out;
    if (warmup < 2)
      out << "slam.warmup must be >= 2, got " << warmup;
    else if (buffer < warmup)
      out << "slam.buffer must be >= slam.warmup (" << warmup << "), got " << buffer;
    else if (!(motion_thresh > 0))
      out << "motion_filter.thresh must be > 0, got " << motion_thresh;
    else if (!(keyframe_thresh >= 0))
      out << "slam.keyframe_thresh must be >= 0, got " << keyframe_thresh;
    else if (!(beta >= 0 && beta <= 1))
      out << "slam.beta must be in [0, 1], got " << beta;
    else if (depth_window < 1)
      out << "slam.depth_window must be >= 1, got " << depth_window;
    else if (!(depth_quantile >= 0 && depth_quantile <= 1))
      out << "slam.depth_quantile must be in [0, 1], got " << depth_quantile;
    else if (!(motion_damping >= 0 && motion_damping <= 1))
      out << "slam.motion_damping must be in [0, 1], got " << motion_damping;
    else if (track_stride < 1)
      out << "slam.track_stride must be >= 1, got " << track_stride;
    else if (frontend.window < 2)
      out << "frontend.window must be >= 2, got " << frontend.window;
    else if (frontend.max_age < 1)
      out << "frontend.max_age must be >= 1, got " << frontend.max_age;
    else if (frontend.max_edges < 2)
      out << "frontend.max_edges must be >= 2, got " << frontend.max_edges;
    else if (frontend.iterations < 1)
      out << "frontend.iterations must be >= 1, got " << frontend.iterations;
    else if (frontend.extra_iterations < 0)
      out << "frontend.extra_iterations must be >= 0, got " << frontend.extra_iterations;
    else if (frontend.init_iterations < 1)
      out << "frontend.init_iterations must be >= 1, got " << frontend.init_iterations;
    else if (backend.edges_per_keyframe < 2)
      out << "backend.edges_per_keyframe must be >= 2, got " << backend.edges_per_keyframe;
    else if (backend.every < 0)
      out << "backend.every must be >= 0, got " << backend.every;
    else if (filler.iterations < 1)
      out << "filler.iterations must be >= 1, got " << filler.iterations;
    else if (filler.max_pending < 1)
      out << "filler.max_pending must be >= 1, got " << filler.max_pending;
    for (const int64_t pass : backend.passes) {
      if (pass < 1 && out.tellp() == 0) out << "backend.passes must all be >= 1, got " << pass;
    }
    if (out.tellp() > 0) return out.str();
    for (const std::string& message :
         {validate_proximity(frontend.proximity, "frontend"), validate_proximity(backend.proximity, "backend"),
          validate_ba(frontend.ba, "frontend.ba"), validate_ba(backend.ba, "backend.ba"),
          validate_ba(filler.ba, "filler.ba")}) {
      if (!message.empty()) return message;
    }
    return "";
  }();
  FSLAM_CHECK(message.empty(), message);
}

}  // namespace fslam::slam
