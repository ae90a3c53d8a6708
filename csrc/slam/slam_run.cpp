#include "fslam/slam/slam_run.h"

#include <ATen/ATen.h>

#include <chrono>
#include <vector>

#include "fslam/base/atomic_file.h"
#include "fslam/base/run_folder.h"
#include "fslam/eval/trajectory_metrics.h"
#include "fslam/eval/trajectory_plot.h"
#include "fslam/slam/slam_outputs.h"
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
  SlamOptions slam = options.slam;
  if (slam.filler.mode == FillerMode::kAuto) {
    slam.filler.mode = input.replayable() ? FillerMode::kFinal : FillerMode::kOnline;
  }
  FSLAM_CHECK(slam.filler.mode != FillerMode::kFinal || input.replayable(), input.name(),
              ": filler.mode final reads the frames again after the global BA, which a live stream cannot; use "
              "filler.mode=online (or auto)");
  FSLAM_CHECK(
      slam.track_stride == 1 || slam.filler.mode == FillerMode::kFinal, input.name(), ": slam.track_stride ",
      slam.track_stride, " poses the untracked frames with the final filler, which ",
      input.replayable() ? "filler.mode online disables" : "a live stream cannot run (it cannot be read again)");
  SlamSystem system(slam, std::move(source), input.height(), input.width());
  std::vector<double> truth_stamps;
  std::vector<at::Tensor> truth_poses;
  const auto start = std::chrono::steady_clock::now();
  int64_t frames = 0;
  while (std::optional<data::Frame> frame = input.next()) {
    if (frame->cam_from_world) {
      truth_stamps.push_back(frame->timestamp);
      truth_poses.push_back(*frame->cam_from_world);
    }
    ++frames;
    const bool tracked = (frames - 1) % slam.track_stride == 0;
    if (!tracked) system.add_untracked(*frame);
    const bool more = !tracked || system.track(*frame);
    if (on_progress) {
      SlamProgress progress;
      progress.frames = frames;
      progress.total = input.size();
      progress.keyframes = system.keyframes();
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      progress.fps = seconds > 0 ? frames / seconds : 0;
      progress.eta_seconds = progress.total >= 0 && progress.fps > 0 ? (progress.total - frames) / progress.fps : 0;
      on_progress(progress);
    }
    if (!more) break;
    if (stop != nullptr && stop->load()) {
      summary.interrupted = true;
      break;
    }
  }
  summary.skipped = input.skipped();
  FSLAM_CHECK(frames > 0, input.name(), ": no frames",
              summary.skipped.empty() ? std::string()
                                      : " (" + std::to_string(summary.skipped.size()) +
                                            " could not be read, the first: " + summary.skipped[0] + ")");
  const SlamResult result = system.finish([&input](int64_t index) { return input.read(index); });
  // The keyframes' images at the working resolution where the input can be read again (a live stream keeps none).
  KeyframeImageSource keyframe_image;
  if (input.replayable()) keyframe_image = [&input](int64_t index) { return input.read(index).image; };
  const SlamOutputFiles outputs = write_slam_outputs(options.output, result, {}, keyframe_image);
  summary.files.written.insert(summary.files.written.end(), outputs.written.begin(), outputs.written.end());
  summary.files.cloud_points = outputs.cloud_points;
  summary.stats = result.stats;
  summary.complete = result.complete;
  if (options.plot && truth_stamps.size() >= 3) {
    std::vector<double> stamps;
    std::vector<at::Tensor> poses;
    for (const FramePose& p : result.frames) {
      stamps.push_back(p.timestamp);
      poses.push_back(p.cam_from_world);
    }
    eval::TrajectoryEvalOptions evaluation;
    evaluation.alignment = eval::Alignment::kSim3;
    const eval::AteResult ate = eval::compute_ate(world_from_cam_trajectory(truth_stamps, truth_poses),
                                                  world_from_cam_trajectory(stamps, poses), evaluation);
    const fs::path plot = base::RunFolder(options.output).trajectory_plot();
    eval::write_trajectory_plot(ate, plot);
    summary.files.written.push_back(plot);
    summary.ate_rmse = ate.stats.rmse;
    summary.ate_frames = static_cast<int64_t>(ate.est.size());
  }
  return summary;
}

}  // namespace fslam::slam
