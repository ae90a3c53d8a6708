#include "fslam/slam/trajectory_filler.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <map>

#include "fslam/geom/se3.h"
#include "fslam/slam/host_sync.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

// Frames per motion-only batch: bounds the filler's graph (2 edges per frame).
constexpr size_t kBatchFrames = 16;

at::Tensor identity_pose() {
  at::Tensor pose = at::zeros({7}, at::kDouble);
  pose[6] = 1.0;
  return pose;
}

// The slot of the last keyframe with a frame index below `frame_index` (−1: none).
int64_t slot_before(const KeyframeBuffer& buffer, int64_t frame_index) {
  int64_t slot = -1;
  for (int64_t s = 0; s < buffer.size() && buffer.frame_index(s) < frame_index; ++s) slot = s;
  return slot;
}

int64_t slot_of(const KeyframeBuffer& buffer, int64_t frame_index) {
  for (int64_t s = 0; s < buffer.size(); ++s) {
    if (buffer.frame_index(s) == frame_index) return s;
  }
  return -1;
}

// Below this baseline (map units) the scale of a relative pose is not measurable (e.g. a pure rotation).
constexpr double kMinBaseline = 1e-6;

// The keyframes' poses [size, 7] float64 on the host, in one read: the filler's bookkeeping (relative poses,
// baselines) is host-side.
at::Tensor host_poses(const KeyframeBuffer& buffer) {
  return read_to_host(buffer.poses(), at::kDouble);
}

// Distance between the camera centres of two keyframes given by frame index (0 when either is missing);
// `poses` = host_poses(buffer).
double baseline_between(const at::Tensor& poses, const KeyframeBuffer& buffer, int64_t a, int64_t b) {
  const int64_t sa = slot_of(buffer, a), sb = slot_of(buffer, b);
  if (sa < 0 || sb < 0) return 0;
  const at::Tensor ca = geom::se3::inv(poses[sa]).narrow(0, 0, 3);
  const at::Tensor cb = geom::se3::inv(poses[sb]).narrow(0, 0, 3);
  return (ca - cb).norm().item<double>();  // a host tensor: no device read
}

}  // namespace

TrajectoryFiller::TrajectoryFiller(FillerOptions options) : options_(std::move(options)) {}

void TrajectoryFiller::add_keyframe(int64_t frame_index, double timestamp) {
  records_.push_back({frame_index, timestamp, frame_index, identity_pose(), true, -1, 0});
}

void TrajectoryFiller::add_pending(int64_t frame_index, double timestamp, FrameEncoding encoding,
                                   at::Tensor grid_intrinsics) {
  records_.push_back({frame_index, timestamp, -1, at::Tensor(), false, -1, 0});
  pending_.push_back({static_cast<int64_t>(records_.size()) - 1, std::move(encoding), std::move(grid_intrinsics)});
}

void TrajectoryFiller::fill(FlowSource& source, const KeyframeBuffer& buffer, const FrameReplay& replay) {
  if (pending_.empty() || buffer.size() == 0) return;
  // Group by the keyframe before each frame; a group is posed against that keyframe and the next one.
  std::map<int64_t, std::vector<Pending>> groups;
  for (Pending& p : pending_) {
    const int64_t before = slot_before(buffer, records_[p.record].frame_index);
    FSLAM_CHECK(before >= 0, "trajectory filler: frame ", records_[p.record].frame_index, " has no keyframe before it");
    groups[before].push_back(std::move(p));
  }
  pending_.clear();
  for (auto& [before, group] : groups) {
    const int64_t after = before + 1 < buffer.size() ? before + 1 : -1;
    for (size_t start = 0; start < group.size(); start += kBatchFrames) {
      const size_t end = std::min(group.size(), start + kBatchFrames);
      fill_batch(source, buffer, std::vector<Pending>(group.begin() + start, group.begin() + end), before, after,
                 replay);
    }
  }
}

void TrajectoryFiller::fill_batch(FlowSource& source, const KeyframeBuffer& buffer, std::vector<Pending> batch,
                                  int64_t before_slot, int64_t after_slot, const FrameReplay& replay) {
  for (Pending& p : batch) {
    if (!p.encoding.empty()) continue;
    FSLAM_CHECK(replay != nullptr, "trajectory filler: frame ", records_[p.record].frame_index,
                " was kept without its encoding (final mode) and no input to read it again was given");
    p.encoding = source.encode(replay(records_[p.record].frame_index), p.intrinsics);
  }
  std::vector<int64_t> keyframes{before_slot};
  if (after_slot >= 0 && options_.from_next_keyframe) keyframes.push_back(after_slot);
  const int64_t k = static_cast<int64_t>(keyframes.size()), m = static_cast<int64_t>(batch.size());
  const int64_t h = buffer.grid_height(), w = buffer.grid_width();
  const at::Tensor slots = upload(at::tensor(keyframes, at::kLong), buffer.device());
  const at::Tensor anchor_pose = buffer.poses()[before_slot];

  // Each frame starts between its keyframes, interpolated by time on SE(3) (DROID-SLAM trajectory_filler.py
  // __fill: exp(w·log(T_after·T_before⁻¹))·T_before, w = (t − t_before)/(t_after − t_before)); at the anchor's pose
  // when no keyframe follows yet.
  std::vector<at::Tensor> initial{buffer.poses().index_select(0, slots)};
  const at::Tensor before_pose = anchor_pose.to(at::kDouble);
  const at::Tensor motion =
      after_slot >= 0
          ? geom::se3::log(geom::se3::mul(buffer.poses()[after_slot].to(at::kDouble), geom::se3::inv(before_pose)))
          : at::Tensor();
  const double t_before = buffer.timestamp(before_slot), t_after = after_slot >= 0 ? buffer.timestamp(after_slot) : 0;
  for (const Pending& p : batch) {
    at::Tensor pose = anchor_pose.view({1, 7});
    if (motion.defined() && t_after > t_before) {
      const double w = std::clamp((records_[p.record].timestamp - t_before) / (t_after - t_before), 0.0, 1.0);
      pose = geom::se3::mul(geom::se3::exp(w * motion), before_pose).to(at::kFloat).view({1, 7});
    }
    initial.push_back(pose);
  }
  GraphUpdate update;
  std::vector<at::Tensor> intrinsics{buffer.intrinsics().index_select(0, slots)};
  for (const Pending& p : batch) intrinsics.push_back(p.intrinsics.to(at::kFloat).view({1, 4}));
  update.poses = at::cat(initial).unsqueeze(0);
  update.disps =
      at::cat({buffer.disps().index_select(0, slots), at::ones({m, h, w}, buffer.disps().options())}).unsqueeze(0);
  update.intrinsics = at::cat(intrinsics).unsqueeze(0);
  std::vector<int64_t> ii, jj;
  for (int64_t f = 0; f < m; ++f) {
    for (int64_t q = 0; q < k; ++q) {
      ii.push_back(q);
      jj.push_back(k + f);
    }
  }
  update.ii = at::tensor(ii, at::kLong);
  update.jj = at::tensor(jj, at::kLong);
  for (const int64_t s : keyframes) update.encodings.push_back(&buffer.encoding(s));
  for (const Pending& p : batch) update.encodings.push_back(&p.encoding);
  std::vector<EdgeFlowState> states(ii.size());
  for (EdgeFlowState& s : states) update.edge_states.push_back(&s);
  update.ba = options_.ba;
  update.ba.fixed_poses = k;
  update.ba.use_geometry = false;                // the batch's frames have no optimised depth (DESIGN.md §7)
  update.ba.motion_only = options_.motion_only;  // DROID-SLAM: the keyframes' depths stay as the map has them
  update.memory_efficient = true;
  // A source with fixed targets reports when its updates stop lowering the cost (GraphUpdate::converged): the
  // batch's remaining updates would repeat the same steps.
  for (int64_t iteration = 0; iteration < options_.iterations && !update.converged; ++iteration) source.update(update);

  // Two reads per batch: its solved poses and the keyframes' poses.
  const at::Tensor poses = read_to_host(update.poses[0], at::kDouble);
  FSLAM_CHECK(at::isfinite(poses).all().item<bool>(), "trajectory filler produced non-finite poses");
  const at::Tensor keyframe_poses = host_poses(buffer);
  const at::Tensor anchor_inverse = geom::se3::inv(keyframe_poses[before_slot]);
  const int64_t anchor = buffer.frame_index(before_slot), after = after_slot >= 0 ? buffer.frame_index(after_slot) : -1;
  const double baseline = after >= 0 ? baseline_between(keyframe_poses, buffer, anchor, after) : 0;
  for (int64_t f = 0; f < m; ++f) {
    Record& record = records_[batch[f].record];
    record.anchor = anchor;
    record.relative = geom::se3::mul(poses[k + f], anchor_inverse);
    record.after = after;
    record.baseline = baseline;
  }
}

void TrajectoryFiller::on_keyframe_removed(const KeyframeBuffer& buffer, int64_t slot) {
  FSLAM_CHECK(slot >= 1 && slot < buffer.size(), "trajectory filler: cannot remove keyframe slot ", slot);
  const int64_t removed = buffer.frame_index(slot), anchor = buffer.frame_index(slot - 1);
  if (options_.mode == FillerMode::kFinal) {
    // DROID-SLAM's filler poses every frame of the stream after the global BA (trajectory_filler.py __call__), a
    // keyframe the frontend removed like any other: its record waits with the non-keyframes, read again at the end.
    // (No other record refers to it: in final mode nothing is posed before the end.)
    for (size_t r = 0; r < records_.size(); ++r) {
      if (records_[r].frame_index != removed) continue;
      records_[r] = {removed, records_[r].timestamp, -1, at::Tensor(), false, -1, 0};
      pending_.push_back({static_cast<int64_t>(r), FrameEncoding{}, buffer.intrinsics()[slot].clone()});
    }
    return;
  }
  const at::Tensor keyframe_poses = host_poses(buffer);
  // T_removed·T_anchor⁻¹: carries poses relative to the removed keyframe over to the one before it.
  const at::Tensor offset = geom::se3::mul(keyframe_poses[slot], geom::se3::inv(keyframe_poses[slot - 1]));
  const int64_t next = slot + 1 < buffer.size() ? buffer.frame_index(slot + 1) : -1;
  for (Record& record : records_) {
    if (record.anchor != removed && record.after != removed) continue;
    record.relative = scaled_relative(record, keyframe_poses, buffer);
    if (record.anchor == removed) {
      record.relative = geom::se3::mul(record.relative, offset);
      record.keyframe = false;
      record.anchor = anchor;
      if (record.after < 0) record.after = next;
    }
    if (record.after == removed) record.after = next;
    record.baseline = record.after >= 0 ? baseline_between(keyframe_poses, buffer, record.anchor, record.after) : 0;
  }
}

at::Tensor TrajectoryFiller::scaled_relative(const Record& record, const at::Tensor& keyframe_poses,
                                             const KeyframeBuffer& buffer) const {
  if (record.after < 0 || record.baseline < kMinBaseline) return record.relative;
  const double now = baseline_between(keyframe_poses, buffer, record.anchor, record.after);
  if (now < kMinBaseline) return record.relative;
  at::Tensor relative = record.relative.clone();
  relative.narrow(0, 0, 3).mul_(now / record.baseline);
  return relative;
}

std::vector<FramePose> TrajectoryFiller::resolve(const KeyframeBuffer& buffer) const {
  std::vector<FramePose> poses;
  poses.reserve(records_.size());
  const at::Tensor keyframe_poses = host_poses(buffer);  // the one read of resolve()
  int64_t last_keyframe_slot = -1;
  for (const Record& record : records_) {
    FramePose pose;
    pose.frame_index = record.frame_index;
    pose.timestamp = record.timestamp;
    pose.keyframe = record.keyframe;
    if (record.anchor >= 0) {
      const int64_t slot = slot_of(buffer, record.anchor);
      FSLAM_CHECK(slot >= 0, "trajectory filler: anchor keyframe ", record.anchor, " is not in the buffer");
      pose.cam_from_world = geom::se3::mul(scaled_relative(record, keyframe_poses, buffer), keyframe_poses[slot]);
      if (record.keyframe) last_keyframe_slot = slot;
    } else {
      // Not yet posed: the keyframe before it (or the identity before the first keyframe).
      const int64_t slot = last_keyframe_slot >= 0 ? last_keyframe_slot : slot_before(buffer, record.frame_index);
      pose.cam_from_world = slot >= 0 ? keyframe_poses[slot].clone() : identity_pose();
    }
    poses.push_back(std::move(pose));
  }
  return poses;
}

}  // namespace fslam::slam
