// A PNG of an aligned trajectory pair: the reference in grey, the aligned estimate coloured by its per-pose ATE
// (jet colour map, blue = min, red = max, with a colour bar), seen from the top: the plane of the two axes along
// which the reference extends most (x–y for a ground robot with z up, x–z for a TUM-style camera trajectory).
#pragma once

#include <array>
#include <filesystem>
#include <string>

#include "fslam/eval/trajectory_metrics.h"

namespace fslam::eval {

struct TrajectoryPlotOptions {
  int width = 1000;   // pixels, >= 200
  int height = 800;   // pixels, >= 200
  std::string title;  // empty: "ATE rmse <value> m, <alignment>, <n> pairs"
  void check() const;
};

struct TrajectoryPlotInfo {
  std::array<int, 2> axes{0, 1};  // world axes shown horizontally and vertically (0 = x, 1 = y, 2 = z)
};

// Writes `path` (PNG); throws fslam::Error when it cannot be written.
TrajectoryPlotInfo write_trajectory_plot(const AteResult& result, const std::filesystem::path& path,
                                         const TrajectoryPlotOptions& options = {});

}  // namespace fslam::eval
