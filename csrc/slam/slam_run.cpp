#include "fslam/slam/slam_run.h"

#include <ATen/ATen.h>

#include <chrono>
#include <vector>

#include "fslam/base/atomic_file.h"
#include "fslam/base/run_folder.h"
#include "fslam/eval/trajectory_metrics.h"
#include "fslam/eval/trajectory_plot.h"
#include "fslam/slam/slam_outputs.h"
#include "fslam/slam/slam_session.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace fs = std::filesystem;

FrameInput::FrameInput(std::unique_ptr<data::Sequence> sequence) : sequence_(std::move(sequence)) {
  FSLAM_CHECK(sequence_ != nullptr, "FrameInput: no sequence");
}

FrameInput::FrameInput(std::unique_ptr<data::LiveStream> live) : live_(std::move(live)) {
  FSLAM_CHECK(live_ != nullptr, "FrameInput: no live stream");
}

std::optional<data::Frame> FrameInput::next() {
  if (live_) return live_->next();
  while (next_ < sequence_->size()) {
    try {
      return sequence_->read(next_++);
    } catch (const Error& error) {
      skipped_.emplace_back(error.what());
    }
  }
  return std::nullopt;
}

data::Frame FrameInput::read(int64_t index) {
  FSLAM_CHECK(sequence_ != nullptr, name(), ": a live stream cannot be read again (use filler.mode=online)");
  return sequence_->read(index);
}

int64_t FrameInput::size() const {
  return sequence_ ? sequence_->size() : -1;
}
std::string FrameInput::name() const {
  return live_ ? live_->name() : sequence_->name();
}
int64_t FrameInput::height() const {
  return live_ ? live_->height() : sequence_->height();
}
int64_t FrameInput::width() const {
  return live_ ? live_->width() : sequence_->width();
}

SlamRunSummary run_slam(const SlamRunOptions& options, FrameInput& input, std::shared_ptr<FlowSource> source,
                        const std::function<void(const SlamProgress&)>& on_progress, const std::atomic<bool>* stop) {
  FSLAM_CHECK(!options.output.empty(), "slam: the output directory is empty");
  fs::create_directories(options.output);
  SlamRunSummary summary;
  if (!options.config_yaml.empty()) {
    const base::RunFolder folder(options.output);
    base::write_file_atomic(folder.config(), options.config_yaml);
    summary.files.written.push_back(folder.config());
  }
  SlamSession session(options.slam, std::move(source), input.replayable(), input.name());
  const auto start = std::chrono::steady_clock::now();
  while (std::optional<data::Frame> frame = input.next()) {
    const bool more = session.add(*frame);
    if (on_progress) {
      SlamProgress progress;
      progress.frames = session.frames();
      progress.total = input.size();
      progress.keyframes = session.keyframes();
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      progress.fps = seconds > 0 ? progress.frames / seconds : 0;
      progress.eta_seconds =
          progress.total >= 0 && progress.fps > 0 ? (progress.total - progress.frames) / progress.fps : 0;
      on_progress(progress);
    }
    if (!more) break;
    if (stop != nullptr && stop->load()) {
      summary.interrupted = true;
      break;
    }
  }
  summary.skipped = input.skipped();
  FSLAM_CHECK(session.frames() > 0, input.name(), ": no frames",
              summary.skipped.empty() ? std::string()
                                      : " (" + std::to_string(summary.skipped.size()) +
                                            " could not be read, the first: " + summary.skipped[0] + ")");
  const SlamResult result = session.finish([&input](int64_t index) { return input.read(index); });
  // The keyframes' images at the working resolution where the input can be read again (a live stream keeps none).
  KeyframeImageSource keyframe_image;
  if (input.replayable()) keyframe_image = [&input](int64_t index) { return input.read(index).image; };
  const SlamOutputFiles outputs = write_slam_outputs(options.output, result, {}, keyframe_image);
  summary.files.written.insert(summary.files.written.end(), outputs.written.begin(), outputs.written.end());
  summary.files.cloud_points = outputs.cloud_points;
  summary.stats = result.stats;
  summary.complete = result.complete;
  if (options.plot && session.ground_truth().size() >= 3) {
    eval::TrajectoryEvalOptions evaluation;
    evaluation.alignment = eval::Alignment::kSim3;
    const eval::AteResult ate =
        eval::compute_ate(session.ground_truth(), world_from_cam_trajectory(result), evaluation);
    const fs::path plot = base::RunFolder(options.output).trajectory_plot();
    eval::write_trajectory_plot(ate, plot);
    summary.files.written.push_back(plot);
    summary.ate_rmse = ate.stats.rmse;
    summary.ate_frames = static_cast<int64_t>(ate.est.size());
  }
  return summary;
}

}  // namespace fslam::slam
