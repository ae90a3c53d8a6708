#include "fslam/eval/trajectory_plot.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "fslam/base/atomic_file.h"
#include "fslam/eval/nice_ticks.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

std::string format(double v, int precision = 4) {
  std::ostringstream out;
  out << std::setprecision(precision) << v;
  return out.str();
}

// Jet colour (BGR) of t ∈ [0, 1].
cv::Scalar jet(double t) {
  static const cv::Mat lut = [] {
    cv::Mat ramp(256, 1, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<uchar>(i) = static_cast<uchar>(i);
    cv::Mat colours;
    cv::applyColorMap(ramp, colours, cv::COLORMAP_JET);
    return colours;
  }();
  const int i = std::clamp(static_cast<int>(std::lround(t * 255.0)), 0, 255);
  const cv::Vec3b c = lut.at<cv::Vec3b>(i);
  return cv::Scalar(c[0], c[1], c[2]);
}

}  // namespace

void TrajectoryPlotOptions::check() const {
  FSLAM_CHECK(width >= 200 && height >= 200, "trajectory plot: size ", width, "x", height, " is below 200x200");
}

TrajectoryPlotInfo write_trajectory_plot(const AteResult& result, const std::filesystem::path& path,
                                         const TrajectoryPlotOptions& options) {
  options.check();
  FSLAM_CHECK(
      !result.ref.empty() && result.ref.size() == result.est.size() && result.errors.size() == result.ref.size(),
      "trajectory plot: the ATE result holds no aligned pairs");
  // The two axes of largest extent of the reference.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& p : result.ref.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d extent = hi - lo;
  int drop = 0;
  extent.minCoeff(&drop);
  TrajectoryPlotInfo info;
  info.axes = drop == 0 ? std::array<int, 2>{1, 2} : drop == 1 ? std::array<int, 2>{0, 2} : std::array<int, 2>{0, 1};
  const int ax = info.axes[0], ay = info.axes[1];
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto* t : {&result.ref, &result.est}) {
    for (const auto& p : t->positions) {
      x0 = std::min(x0, p(ax));
      x1 = std::max(x1, p(ax));
      y0 = std::min(y0, p(ay));
      y1 = std::max(y1, p(ay));
    }
  }
  const double span = std::max({x1 - x0, y1 - y0, 1e-6});
  // Plot area: margins for labels (left/bottom) and the colour bar (right); equal scale on both axes.
  const int left = 80, right = 130, top = 50, bottom = 60;
  const int area_w = options.width - left - right, area_h = options.height - top - bottom;
  const double scale =
      std::min(area_w / std::max(x1 - x0, 1e-9 * span), area_h / std::max(y1 - y0, 1e-9 * span)) * 0.95;
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  auto to_pixel = [&](const Eigen::Vector3d& p) {
    return cv::Point2d(left + 0.5 * area_w + (p(ax) - cx) * scale, top + 0.5 * area_h - (p(ay) - cy) * scale);
  };
  cv::Mat image(options.height, options.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar black(0, 0, 0), grey(150, 150, 150);
  cv::rectangle(image, cv::Point(left, top), cv::Point(left + area_w, top + area_h), black, 1);
  // Ticks at round numbers (1, 2, 5 × 10^k metres) over the visible range of each axis.
  const double half_w = 0.5 * area_w / scale, half_h = 0.5 * area_h / scale;
  const AxisTicks x_ticks = nice_ticks(cx - half_w, cx + half_w), y_ticks = nice_ticks(cy - half_h, cy + half_h);
  for (const double vx : x_ticks.values) {
    const double fx = left + 0.5 * area_w + (vx - cx) * scale;
    const std::string label = format_tick(x_ticks, vx);
    cv::line(image, cv::Point2d(fx, top + area_h), cv::Point2d(fx, top + area_h + 6), black, 1);
    cv::putText(image, label, cv::Point2d(fx - 3.5 * label.size(), top + area_h + 22), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                black);
  }
  for (const double vy : y_ticks.values) {
    const double fy = top + 0.5 * area_h - (vy - cy) * scale;
    cv::line(image, cv::Point2d(left - 6, fy), cv::Point2d(left, fy), black, 1);
    cv::putText(image, format_tick(y_ticks, vy), cv::Point2d(5, fy + 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, black);
  }
  const char* names[] = {"x [m]", "y [m]", "z [m]"};
  cv::putText(image, names[ax], cv::Point(left + area_w / 2 - 20, options.height - 15), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              black);
  cv::putText(image, names[ay], cv::Point(5, top - 10), cv::FONT_HERSHEY_SIMPLEX, 0.5, black);
  const std::string title = options.title.empty()
                                ? "ATE rmse " + format(result.stats.rmse, 6) + " m, " + to_string(result.alignment) +
                                      ", " + std::to_string(result.pairs.size()) + " pairs"
                                : options.title;
  cv::putText(image, title, cv::Point(left, 30), cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
  // Reference (grey), then the estimate coloured by error.
  for (std::size_t i = 1; i < result.ref.size(); ++i)
    cv::line(image, to_pixel(result.ref.positions[i - 1]), to_pixel(result.ref.positions[i]), grey, 2, cv::LINE_AA);
  const double e0 = result.stats.min, e1 = result.stats.max;
  const double range = e1 > e0 ? e1 - e0 : 1.0;
  for (std::size_t i = 0; i < result.est.size(); ++i) {
    const cv::Scalar colour = jet((result.errors[i] - e0) / range);
    if (i > 0)
      cv::line(image, to_pixel(result.est.positions[i - 1]), to_pixel(result.est.positions[i]), colour, 2, cv::LINE_AA);
    cv::circle(image, to_pixel(result.est.positions[i]), 2, colour, cv::FILLED, cv::LINE_AA);
  }
  // Colour bar with min / max labels.
  const int bar_x = left + area_w + 30, bar_w = 20;
  for (int y = 0; y < area_h; ++y) {
    const cv::Scalar colour = jet(1.0 - static_cast<double>(y) / std::max(area_h - 1, 1));
    cv::line(image, cv::Point(bar_x, top + y), cv::Point(bar_x + bar_w, top + y), colour, 1);
  }
  cv::rectangle(image, cv::Point(bar_x, top), cv::Point(bar_x + bar_w, top + area_h), black, 1);
  cv::putText(image, format(e1, 4) + " m", cv::Point(bar_x + bar_w + 4, top + 10), cv::FONT_HERSHEY_SIMPLEX, 0.4,
              black);
  cv::putText(image, format(e0, 4) + " m", cv::Point(bar_x + bar_w + 4, top + area_h), cv::FONT_HERSHEY_SIMPLEX, 0.4,
              black);
  cv::putText(image, "ATE", cv::Point(bar_x - 5, top - 10), cv::FONT_HERSHEY_SIMPLEX, 0.45, black);
  // Legend.
  cv::line(image, cv::Point(left + 10, top + 15), cv::Point(left + 40, top + 15), grey, 2);
  cv::putText(image, "reference", cv::Point(left + 45, top + 19), cv::FONT_HERSHEY_SIMPLEX, 0.4, black);
  cv::line(image, cv::Point(left + 10, top + 32), cv::Point(left + 40, top + 32), jet(0.8), 2);
  cv::putText(image, "estimate (aligned)", cv::Point(left + 45, top + 36), cv::FONT_HERSHEY_SIMPLEX, 0.4, black);
  std::vector<uchar> png;
  FSLAM_CHECK(cv::imencode(".png", image, png), "cannot encode the plot ", path.string(), " as PNG");
  FSLAM_CHECK(path.parent_path().empty() || std::filesystem::is_directory(path.parent_path()), "cannot write plot ",
              path.string(), ": no directory ", path.parent_path().string());
  base::write_file_atomic(path, std::string(png.begin(), png.end()));
  return info;
}

}  // namespace fslam::eval
