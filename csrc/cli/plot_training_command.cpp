// `fslam plot-training RUN_DIR [--output PNG]`: the curves of a training run (train.output of `fslam train`) as one
// PNG: loss, rotation error, translation error and flow end-point error over the steps, the training rows of
// log.csv in blue and the validation rows of validation.csv (when present) in red.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "command.h"
#include "fslam/base/atomic_file.h"
#include "fslam/train/training_folder.h"
#include "fslam/util/check.h"

namespace fslam::cli {
namespace {

namespace fs = std::filesystem;

struct Series {
  const std::vector<double>* x = nullptr;
  const std::vector<double>* y = nullptr;
  cv::Scalar colour;
  std::string label;
};

std::string format_value(double v) {
  std::ostringstream out;
  out.precision(3);
  out << v;
  return out.str();
}

// One panel: axes with the value range written at the left, the step range below, the series as polylines
// (non-finite values, i.e. skipped steps, are left out).
void draw_panel(cv::Mat& image, const cv::Rect& area, const std::string& title, const std::vector<Series>& series) {
  const cv::Rect plot(area.x + 70, area.y + 30, area.width - 90, area.height - 60);
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const Series& s : series) {
    for (size_t k = 0; k < s.x->size(); ++k) {
      if (!std::isfinite((*s.y)[k])) continue;
      x0 = std::min(x0, (*s.x)[k]);
      x1 = std::max(x1, (*s.x)[k]);
      y0 = std::min(y0, (*s.y)[k]);
      y1 = std::max(y1, (*s.y)[k]);
    }
  }
  cv::rectangle(image, plot, cv::Scalar(0, 0, 0), 1);
  cv::putText(image, title, {area.x + 70, area.y + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  if (!(x0 <= x1 && y0 <= y1)) return;  // no finite value
  if (x1 == x0) x1 = x0 + 1;
  if (y1 == y0) y1 = y0 + std::max(1e-9, std::abs(y0));
  auto to_pixel = [&](double x, double y) {
    return cv::Point(plot.x + static_cast<int>(std::lround((x - x0) / (x1 - x0) * plot.width)),
                     plot.y + plot.height - static_cast<int>(std::lround((y - y0) / (y1 - y0) * plot.height)));
  };
  const cv::Scalar grey(90, 90, 90);
  cv::putText(image, format_value(y1), {area.x + 2, plot.y + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.4, grey, 1, cv::LINE_AA);
  cv::putText(image, format_value(y0), {area.x + 2, plot.y + plot.height}, cv::FONT_HERSHEY_SIMPLEX, 0.4, grey, 1,
              cv::LINE_AA);
  cv::putText(image, "step " + format_value(x0), {plot.x, plot.y + plot.height + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              grey, 1, cv::LINE_AA);
  cv::putText(image, format_value(x1), {plot.x + plot.width - 40, plot.y + plot.height + 18}, cv::FONT_HERSHEY_SIMPLEX,
              0.4, grey, 1, cv::LINE_AA);
  int legend_y = plot.y + 16;
  for (const Series& s : series) {
    std::vector<cv::Point> points;
    for (size_t k = 0; k < s.x->size(); ++k) {
      if (std::isfinite((*s.y)[k])) points.push_back(to_pixel((*s.x)[k], (*s.y)[k]));
    }
    if (points.empty()) continue;
    cv::polylines(image, points, false, s.colour, 1, cv::LINE_AA);
    if (points.size() < 50) {
      for (const cv::Point& p : points) cv::circle(image, p, 2, s.colour, cv::FILLED, cv::LINE_AA);
    }
    cv::putText(image, s.label, {plot.x + plot.width - 110, legend_y}, cv::FONT_HERSHEY_SIMPLEX, 0.45, s.colour, 1,
                cv::LINE_AA);
    legend_y += 16;
  }
}

void plot_training(const fs::path& run_dir, const fs::path& output) {
  namespace column = train::log_column;
  const train::TrainingFolder folder(run_dir);
  std::map<std::string, std::vector<double>> training, validation;
  try {
    training = train::read_log_columns(folder.log());
    if (fs::exists(folder.validation_log())) validation = train::read_log_columns(folder.validation_log());
  } catch (const Error& error) {
    throw Error(std::string("plot-training: ") + error.what());
  }
  for (const char* name :
       {column::kStep, column::kLoss, column::kRotationError, column::kTranslationError, column::kFlowEpe}) {
    FSLAM_CHECK(training.count(name), "plot-training: '", folder.log().string(), "' has no column '", name, "'");
  }
  const cv::Scalar blue(200, 90, 20), red(30, 30, 210);
  auto panel_series = [&](const char* name) {
    std::vector<Series> series{{&training.at(column::kStep), &training.at(name), blue, "train"}};
    if (validation.count(name) && validation.count(column::kStep))
      series.push_back({&validation.at(column::kStep), &validation.at(name), red, "validation"});
    return series;
  };
  const int panel_w = 560, panel_h = 320;
  cv::Mat image(2 * panel_h, 2 * panel_w, CV_8UC3, cv::Scalar(255, 255, 255));
  draw_panel(image, {0, 0, panel_w, panel_h}, "loss", panel_series(column::kLoss));
  draw_panel(image, {panel_w, 0, panel_w, panel_h}, "rotation error (deg)", panel_series(column::kRotationError));
  draw_panel(image, {0, panel_h, panel_w, panel_h}, "translation error", panel_series(column::kTranslationError));
  draw_panel(image, {panel_w, panel_h, panel_w, panel_h}, "flow end-point error (px)", panel_series(column::kFlowEpe));
  if (output.has_parent_path()) fs::create_directories(output.parent_path());
  std::vector<uchar> png;
  FSLAM_CHECK(cv::imencode(".png", image, png), "plot-training: cannot encode '", output.string(), "' as PNG");
  base::write_file_atomic(output, std::string(png.begin(), png.end()));
}

}  // namespace

void add_plot_training_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand("plot-training", "plot a training run's log.csv and validation.csv as PNG");
  auto run_dir = std::make_shared<std::string>();
  auto output = std::make_shared<std::string>();
  command->add_option("run_dir", *run_dir, "the run's output directory (train.output)")->required();
  command->add_option("--output", *output, "PNG to write (default: RUN_DIR/training_curves.png)");
  command->callback([run_dir, output] {
    const fs::path png = output->empty() ? train::TrainingFolder(*run_dir).curves_plot() : fs::path(*output);
    plot_training(*run_dir, png);
    std::printf("%s\n", png.string().c_str());
  });
}

}  // namespace fslam::cli
