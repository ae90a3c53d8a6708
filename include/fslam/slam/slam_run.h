// The online SLAM run behind `fslam slam`, as train::run_training is the one behind `fslam train`: frames from an
// input into one SlamSession (slam_session.h, the loop's body Python's fslam.Slam shares), a progress report per
// frame, a stop flag, and the results written into a directory.
//
// filler.mode auto becomes final for a sequence (the non-keyframes are read again after the global BA, as
// DROID-SLAM) and online for a live stream (resolve_filler_mode); final with a live stream is an error. The run tracks
// frames until the input ends, the stop flag is set (Ctrl-C in the CLI: the run then finishes with the frames so far)
// or the keyframe buffer is full; then the global BA and the filler run (SlamSystem::finish) and every output is
// written atomically into options.output: config.yaml (options.config_yaml), the files of slam_outputs.h, and with
// options.plot trajectory.png (the estimate Sim(3)-aligned to the input's ground truth).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fslam/data/live_stream.h"
#include "fslam/data/sequence.h"
#include "fslam/slam/flow_source.h"
#include "fslam/slam/slam_outputs.h"
#include "fslam/slam/slam_system.h"

namespace fslam::slam {

// Where the frames come from: a dataset sequence (known length) or a live stream (open-ended).
class FrameInput {
 public:
  explicit FrameInput(std::unique_ptr<data::Sequence> sequence);
  explicit FrameInput(std::unique_ptr<data::LiveStream> live);

  // The next frame. A sequence frame that cannot be read (a missing, corrupt or wrongly sized image: the reader's
  // error names the file) is skipped and its error kept in skipped(): one bad file does not end an hour-long run.
  std::optional<data::Frame> next();
  const std::vector<std::string>& skipped() const { return skipped_; }
  // Frame `index` again (a sequence only: throws fslam::Error for a live stream).
  data::Frame read(int64_t index);
  bool replayable() const { return sequence_ != nullptr; }
  int64_t size() const;  // −1: unknown (live)
  std::string name() const;
  int64_t height() const;
  int64_t width() const;

 private:
  std::unique_ptr<data::Sequence> sequence_;
  std::unique_ptr<data::LiveStream> live_;
  int64_t next_ = 0;
  std::vector<std::string> skipped_;
};

struct SlamRunOptions {
  SlamOptions slam;
  std::filesystem::path output;  // created when missing
  std::string config_yaml;       // written as output/config.yaml; empty: not written
  bool plot = false;             // trajectory.png and the Sim(3) ATE against the input's ground-truth poses
};

struct SlamProgress {
  int64_t frames = 0;  // tracked so far
  int64_t total = -1;  // the input's length (−1: live)
  int64_t keyframes = 0;
  double fps = 0;          // frames per second since the first frame
  double eta_seconds = 0;  // 0 when the length is unknown
};

struct SlamRunSummary {
  base::RunStats stats;
  bool complete = true;      // false: the keyframe buffer filled up (stats.message says why); outputs are written
  bool interrupted = false;  // the stop flag ended the input early
  std::vector<std::string> skipped;  // the reader's error for each frame that could not be read (FrameInput::next)
  SlamOutputFiles files;             // config.yaml and trajectory.png included
  // options.plot with ≥ 3 ground-truth poses: the Sim(3) ATE RMSE (m) and the frames it aligned.
  std::optional<double> ate_rmse;
  int64_t ate_frames = 0;
};

// Throws fslam::Error when the input gives no frame (nothing is written then but config.yaml).
SlamRunSummary run_slam(const SlamRunOptions& options, FrameInput& input, std::shared_ptr<FlowSource> source,
                        const std::function<void(const SlamProgress&)>& on_progress = {},
                        const std::atomic<bool>* stop = nullptr);

}  // namespace fslam::slam
