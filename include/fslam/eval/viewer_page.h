// One self-contained HTML page that shows a SLAM run in the browser (`fslam view`): the coloured point cloud, the
// estimated trajectory, the ground truth after the evaluation's Sim(3) alignment where given, the keyframes' camera
// frusta (a click shows the keyframe's image) and a frame slider that replays the trajectory; orbit, pan and zoom.
//
// Nothing is loaded from the network: the WebGL code is ours and the data is embedded as base64 typed arrays
// (float32 positions, uint8 colours) and data: URLs (the keyframe PNGs), in a JSON script element. The page reports
// its state for automated checks: <body data-status="rendered"> after the first frame is drawn, "error" and a line in
// <pre id="errors"> for any script error.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>

#include "fslam/base/trajectory.h"
#include "fslam/eval/slam_results.h"

namespace fslam::eval {

struct ViewerOptions {
  // Points embedded at most (a uniform subsample of the cloud beyond it): 20 bytes of base64 per point, so the
  // default keeps the cloud at 30 MB and the page below ~50 MB with the keyframe images.
  std::size_t max_points = 1'500'000;
  std::string title;  // empty: the results directory's name
  // The reference trajectory in the estimate's frame (camera→world), drawn beside the estimate; see
  // ground_truth_in_estimate_frame().
  std::optional<base::Trajectory> ground_truth;
  void check() const;
};

struct ViewerPageInfo {
  std::size_t points_shown = 0, points_total = 0;
  std::size_t bytes = 0;  // size of the page
};

// The reference positions mapped into the estimate's frame by the inverse of the ATE's est → ref Sim(3), so that
// they overlay the cloud: x_est = R⁻¹·(x_ref − t) / s, for the associated pairs.
base::Trajectory ground_truth_in_estimate_frame(const base::Trajectory& ground_truth, const base::Trajectory& estimate);

std::string viewer_page_html(const SlamResults& results, const ViewerOptions& options, ViewerPageInfo* info = nullptr);

// Writes viewer_page_html() atomically.
ViewerPageInfo write_viewer_page(const std::filesystem::path& path, const SlamResults& results,
                                 const ViewerOptions& options = {});

}  // namespace fslam::eval
