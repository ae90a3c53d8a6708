// Poses every non-keyframe (DROID-SLAM's trajectory filler), in one of two modes (FillerMode, slam_options.h):
// final (DROID-SLAM's: after the global BA, every non-keyframe read again through a replay of the input and posed
// one batch at a time, so at most one batch of encodings is held) or online (during the run, for a live input: the
// non-keyframes wait with their encodings until the next keyframe, or until `max_pending` of them have
// accumulated, and are posed against the map of that moment).
//
// A batch: the pending frames between two consecutive keyframes (at most 16 of them; DROID-SLAM batches
// 16 consecutive frames of the stream instead, whichever keyframes they fall between). Each batch is posed by
// motion-only updates (DROID-SLAM trajectory_filler.py: BA with
// motion_only=True): the graph holds the keyframe before the batch and the one after it (when there is one) with
// fixed poses and depths, and the batch's frames with edges from each keyframe to each frame (flow on the
// keyframes' pixels; flow-only BA over the frames' poses alone), each frame starting at the pose interpolated
// between the two keyframes by its timestamp. With `from_next_keyframe` false the graph holds the keyframe before
// alone (the one after still gives the starting pose). A frame's pose is
// then kept relative to the keyframe before it, T_rel = T_frame·T_anchor⁻¹, so later keyframe updates (frontend,
// global BA) carry it along. The translation of T_rel is in the map's scale at filling time; it is rescaled by the
// ratio of the current to the then distance between the two keyframes around the frame (monocular scale changes
// with every global BA). When an anchor keyframe is removed (online mode) its frames move to the keyframe before it;
// in final mode a removed keyframe is posed at the end like any non-keyframe, as DROID-SLAM poses the whole stream.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "fslam/data/frame.h"
#include "fslam/slam/flow_source.h"
#include "fslam/slam/keyframe_buffer.h"
#include "fslam/slam/slam_options.h"

namespace fslam::slam {

struct FramePose {
  int64_t frame_index = 0;
  double timestamp = 0;
  at::Tensor cam_from_world;  // [7] float64 world→camera
  bool keyframe = false;
};

class TrajectoryFiller {
 public:
  explicit TrajectoryFiller(FillerOptions options);

  void add_keyframe(int64_t frame_index, double timestamp);
  void add_pending(int64_t frame_index, double timestamp, FrameEncoding encoding, at::Tensor grid_intrinsics);
  int64_t pending() const { return static_cast<int64_t>(pending_.size()); }
  bool overflowing() const { return pending() >= options_.max_pending; }

  // Poses all pending frames against the keyframes around them (see the header comment). A pending frame added
  // without an encoding (final mode) is read again through `replay` (frame index → frame) and encoded just before
  // its batch, so at most one batch of encodings is held.
  using FrameReplay = std::function<data::Frame(int64_t frame_index)>;
  void fill(FlowSource& source, const KeyframeBuffer& buffer, const FrameReplay& replay = {});
  // Before buffer.remove(slot): the keyframe in `slot` becomes a non-keyframe. Final mode: it waits to be posed at the
  // end like the others (DROID-SLAM's filler poses every frame of the stream); online: it is anchored at slot − 1 with
  // its pose of the moment, and so are its frames.
  void on_keyframe_removed(const KeyframeBuffer& buffer, int64_t slot);
  // Every frame seen so far, in order, with its pose from the buffer's current keyframe poses (pending frames take
  // their preceding keyframe's pose).
  std::vector<FramePose> resolve(const KeyframeBuffer& buffer) const;
  int64_t frames() const { return static_cast<int64_t>(records_.size()); }

 private:
  struct Record {
    int64_t frame_index = 0;
    double timestamp = 0;
    int64_t anchor = -1;  // frame index of the anchor keyframe (itself for a keyframe)
    at::Tensor relative;  // [7] float64 on the host, T_frame·T_anchor⁻¹ (identity for a keyframe)
    bool keyframe = false;
    int64_t after = -1;   // frame index of the keyframe after the frame (−1: none)
    double baseline = 0;  // distance between the anchor's and `after`'s centres when `relative` was set
  };
  // `relative` in the current scale of the map (see the header comment); keyframe_poses: the buffer's poses
  // [size, 7] float64 on the host.
  at::Tensor scaled_relative(const Record& record, const at::Tensor& keyframe_poses,
                             const KeyframeBuffer& buffer) const;
  struct Pending {
    int64_t record = 0;
    FrameEncoding encoding;
    at::Tensor intrinsics;
  };
  void fill_batch(FlowSource& source, const KeyframeBuffer& buffer, std::vector<Pending> batch, int64_t before_slot,
                  int64_t after_slot, const FrameReplay& replay);

  FillerOptions options_;
  std::vector<Record> records_;
  std::vector<Pending> pending_;
};

}  // namespace fslam::slam
