#include "fslam/slam/next_keyframe.h"

#include <ATen/ATen.h>

#include <algorithm>

#include "fslam/geom/se3.h"
#include "fslam/util/check.h"

namespace fslam::slam {

KeyframeGuess next_keyframe_guess(const KeyframeBuffer& buffer, const SlamOptions& options) {
  const int64_t n = buffer.size();
  FSLAM_CHECK(n >= 1, "next_keyframe_guess: the keyframe buffer is empty");
  KeyframeGuess guess;
  guess.pose = buffer.poses()[n - 1].clone();
  if (options.motion_damping > 0 && n >= 2) {
    const at::Tensor newest = buffer.poses()[n - 1].to(at::kDouble);
    const at::Tensor velocity =
        geom::se3::log(geom::se3::mul(newest, geom::se3::inv(buffer.poses()[n - 2].to(at::kDouble))));
    guess.pose = geom::se3::mul(geom::se3::exp(options.motion_damping * velocity), newest).to(at::kFloat);
  }
  // The keyframes [n − 1 − window, n − 1); the newest alone while it is the only one before.
  const int64_t end = std::max<int64_t>(n - 1, 1), begin = std::max<int64_t>(end - options.depth_window, 0);
  // The quantile stays on the buffer's device (no read to the host): broadcast into the new keyframe's map.
  const at::Tensor disp = at::quantile(buffer.disps().narrow(0, begin, end - begin).flatten(), options.depth_quantile);
  guess.disp = disp.to(at::kFloat).expand({buffer.grid_height(), buffer.grid_width()}).contiguous();
  return guess;
}

}  // namespace fslam::slam
