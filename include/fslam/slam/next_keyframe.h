// The initial state of the next keyframe once the system is initialised (DROID-SLAM droid_frontend.py
// _init_next_state, which runs after every frontend update and the initialisation): the pose
// exp(motion_damping·v)·T_newest with v = log(T_newest·T_previous⁻¹) the last keyframe-to-keyframe motion (world→camera
// poses; damping 0 keeps the newest pose), and a constant inverse depth, the `depth_quantile` of the inverse depths of
// the `depth_window` keyframes before the newest one (DROID-SLAM: the median of slots [t1 − 3, t1 − 1)).
#pragma once

#include <ATen/core/Tensor.h>

#include "fslam/slam/keyframe_buffer.h"
#include "fslam/slam/slam_options.h"

namespace fslam::slam {

struct KeyframeGuess {
  at::Tensor pose;  // [7] float32 world→camera
  at::Tensor disp;  // [h, w] float32
};

// The buffer must hold at least one keyframe.
KeyframeGuess next_keyframe_guess(const KeyframeBuffer& buffer, const SlamOptions& options);

}  // namespace fslam::slam
