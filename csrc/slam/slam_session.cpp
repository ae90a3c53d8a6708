#include "fslam/slam/slam_session.h"

#include <utility>

#include "fslam/slam/slam_outputs.h"
#include "fslam/util/check.h"

namespace fslam::slam {

SlamSession::SlamSession(SlamOptions options, std::shared_ptr<FlowSource> source, bool frames_readable_again,
                         std::string input)
    : options_(std::move(options)), source_(std::move(source)), input_(std::move(input)) {
  options_.filler.mode = resolve_filler_mode(options_.filler.mode, frames_readable_again, input_);
  FSLAM_CHECK(
      options_.track_stride == 1 || options_.filler.mode == FillerMode::kFinal, input_, ": slam.track_stride ",
      options_.track_stride, " poses the untracked frames with the final filler, which ",
      frames_readable_again ? "filler.mode online disables" : "a live stream cannot run (it cannot be read again)");
}

bool SlamSession::add(const data::Frame& frame) {
  if (!system_) {
    system_ = std::make_unique<SlamSystem>(options_, source_, frame.height(), frame.width());
    height_ = frame.height();
    width_ = frame.width();
  }
  FSLAM_CHECK(frame.height() == height_ && frame.width() == width_, input_, ": frame ", frame.index, " is ",
              frame.height(), "x", frame.width(), " but the run's first frame was ", height_, "x", width_);
  if (frame.cam_from_world) ground_truth_.push_back(frame.timestamp, world_from_cam(*frame.cam_from_world));
  ++frames_;
  if ((frames_ - 1) % options_.track_stride != 0) {
    system_->add_untracked(frame);
    return !system_->stopped();
  }
  return system_->track(frame);
}

SlamResult SlamSession::finish(const TrajectoryFiller::FrameReplay& read) {
  FSLAM_CHECK(system_ != nullptr, input_, ": no frames");
  return system_->finish(read);
}

}  // namespace fslam::slam
