// The online SLAM system (DESIGN.md §4 slam/): fed frame by frame, it keeps a keyframe buffer and graph and poses
// every frame.
//
// track(frame): the flow source encodes the frame; the motion filter measures its flow against the last keyframe
// (SlamOptions::motion_thresh, grid px). A frame that moved enough becomes a keyframe: once `warmup` keyframes exist
// the system initialises (band edges, updates, proximity edges, updates); after that every keyframe runs the
// frontend (proximity edges within the window, local BA updates, removal of a redundant keyframe). Other frames
// wait for the trajectory filler (filler.mode online: posed in batches during the run; final: after the global BA,
// each read again through finish()'s replay, as DROID-SLAM). finish(): initialises a short sequence, runs the
// global BA backend over all keyframes (memory-efficient correlation), poses the remaining frames and returns
// everything.
//
// Memory is bounded by the buffer: when a keyframe is needed and the buffer is full, the system stops (track
// returns false, stopped() is true, message() says why) and finish() still returns everything so far.
#pragma once

#include <ATen/core/Tensor.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fslam/base/run_stats.h"
#include "fslam/data/frame.h"
#include "fslam/slam/factor_graph.h"
#include "fslam/slam/flow_source.h"
#include "fslam/slam/keyframe_buffer.h"
#include "fslam/slam/peak_memory.h"
#include "fslam/slam/slam_options.h"
#include "fslam/slam/trajectory_filler.h"

namespace fslam::slam {

struct SlamKeyframe {
  int64_t frame_index = 0;
  double timestamp = 0;
  at::Tensor cam_from_world;  // [7] float64
  at::Tensor disp;            // [h, w] float32 inverse depth on the grid
  at::Tensor intrinsics;      // [4] float32 grid intrinsics
  at::Tensor colour;          // [3, h, w] uint8
};

// What the system decided for one tracked frame (tracking.csv): the motion filter's value and the frame's fate.
struct TrackedFrame {
  int64_t frame_index = 0;
  double motion = 0;      // the motion filter's mean flow against the last keyframe (grid px; 0 for the first frame)
  bool keyframe = false;  // added as a keyframe (the first frame, or motion > slam.motion_thresh)
  bool removed = false;   // a keyframe the frontend's redundancy test removed later
  // The frontend's redundancy test after this keyframe was added as keyframe t: the bidirectional frame distance
  // (grid px) of keyframes t − 3 and t − 1 (counting from 1), keyframe t − 2 removed when it is below
  // 2·slam.keyframe_thresh; NaN where no test ran (warm-up, initialisation).
  double redundancy_distance = std::nan("");
};

struct SlamResult {
  std::vector<FramePose> frames;  // every frame tracked, in order
  std::vector<SlamKeyframe> keyframes;
  std::vector<TrackedFrame> tracked;  // every frame track() measured, in order (not the untracked ones)
  base::RunStats stats;               // stats.json
  bool complete = true;               // false when the run stopped early (stats.message says why)
};

class SlamSystem {
 public:
  // Frames must all have the working size height × width (multiples of 8).
  SlamSystem(SlamOptions options, std::shared_ptr<FlowSource> source, int64_t height, int64_t width);

  // Returns false once the system has stopped (buffer full); later calls do nothing and return false.
  bool track(const data::Frame& frame);
  // A frame that is not tracked (slam.track_stride) but posed by the final filler like any non-keyframe: its index,
  // stamp and intrinsics only (filler.mode final; the frame is read again in finish()).
  void add_untracked(const data::Frame& frame);
  // `replay` reads a frame again by its index (filler.mode final: the non-keyframes are posed after the global BA
  // from the frames read again; without it that mode throws fslam::Error).
  SlamResult finish(const TrajectoryFiller::FrameReplay& replay = {});

  bool stopped() const { return stopped_; }
  const std::string& message() const { return message_; }
  int64_t keyframes() const { return buffer_.size(); }
  int64_t frames() const { return filler_.frames(); }
  bool initialized() const { return initialized_; }

 private:
  void add_keyframe(const data::Frame& frame, FrameEncoding encoding, const at::Tensor& grid_intrinsics);
  void initialize();
  void frontend_update();
  void backend_pass(int64_t iterations);
  // Whether two keyframes' full motion (frame distance, β = 1) is within the flow source's reach (FlowSource::reach).
  bool within_reach(int64_t slot_a, int64_t slot_b) const;
  void mark_removed(int64_t frame_index);  // its row of tracked_

  SlamOptions options_;
  std::shared_ptr<FlowSource> source_;
  int64_t height_, width_;
  KeyframeBuffer buffer_;
  FactorGraph graph_;
  TrajectoryFiller filler_;
  bool initialized_ = false;
  bool stopped_ = false;
  bool finished_ = false;
  std::string message_;
  int64_t keyframes_added_ = 0;
  int64_t removed_keyframes_ = 0;
  std::vector<TrackedFrame> tracked_;
  base::StageTimes times_;
  std::chrono::steady_clock::time_point start_;
  int64_t syncs_at_start_ = 0;  // host_syncs() at the start of the run
  bool started_ = false;
};

}  // namespace fslam::slam
