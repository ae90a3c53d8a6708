// One SLAM run fed frame by frame: the part of the loop that `fslam slam` (slam::run_slam, frames from a FrameInput)
// and Python's fslam.Slam (frames from track() calls) share, so that both run it the same way. It resolves
// filler.mode auto (resolve_filler_mode), makes the SlamSystem at the first frame (its size is the run's), adds the
// frames between two tracked ones untracked (slam.track_stride), keeps the ground-truth poses the frames carry, and
// finishes the run.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "fslam/base/trajectory.h"
#include "fslam/data/frame.h"
#include "fslam/slam/flow_source.h"
#include "fslam/slam/slam_system.h"

namespace fslam::slam {

class SlamSession {
 public:
  // `frames_readable_again`: finish() will be given a reader of every frame (a dataset sequence; Python keeps its
  // frames). Throws fslam::Error naming `input` when filler.mode final or slam.track_stride > 1 (which poses the
  // untracked frames with the final filler) cannot be served.
  SlamSession(SlamOptions options, std::shared_ptr<FlowSource> source, bool frames_readable_again,
              std::string input = "the input");

  // Tracks the frame (or adds it untracked between two tracked ones); false once the system stopped (keyframe buffer
  // full). Throws fslam::Error for a frame of another size than the first.
  bool add(const data::Frame& frame);
  // The global BA and the filler; `read` gives frame `index` again (filler.mode final). Throws fslam::Error before
  // the first frame.
  SlamResult finish(const TrajectoryFiller::FrameReplay& read = {});

  const SlamOptions& options() const { return options_; }  // filler.mode resolved
  int64_t frames() const { return frames_; }
  int64_t keyframes() const { return system_ ? system_->keyframes() : 0; }
  bool stopped() const { return system_ && system_->stopped(); }
  std::string message() const { return system_ ? system_->message() : std::string(); }
  // The camera→world poses of the frames that carried one, by timestamp (the reference of the run's plot).
  const base::Trajectory& ground_truth() const { return ground_truth_; }

 private:
  SlamOptions options_;
  std::shared_ptr<FlowSource> source_;
  std::string input_;
  std::unique_ptr<SlamSystem> system_;
  int64_t frames_ = 0;
  int64_t height_ = 0, width_ = 0;  // of the first frame
  base::Trajectory ground_truth_;
};

}  // namespace fslam::slam
