// The distance between two keyframes as the mean magnitude of the flow their current poses and depths induce,
// as DROID-SLAM's frame_distance_kernel (src/droid_kernels.cu) computes it for an edge i → j:
//   every grid pixel p of i with inverse depth d_p gives two flows, the full motion's F_p (T_ij applied to the
//   homogeneous point (x_p, y_p, 1, d_p)) with weight β and the translation-only one F_p^t (the rotation of T_ij
//   removed) with weight 1 − β; a flow counts where its point lies in front of the camera (Z > 0.25, the kernels'
//   MIN_DEPTH), inside the image or not;
//   d(i, j) = Σ_counted w·‖F‖ / Σ_counted w, or 1000 when Σ_counted w < 0.75·Σ_all w.
// Bidirectional (DepthVideo.distance): (d(i, j) + d(j, i)) / 2. Grid pixels.
// Computed on the host in float64, one loop over each pair's pixels, from one read of the map (poses, intrinsics and
// depths, on any device): the callers branch on the result anyway, and the ATen composite it replaced (now the
// test's reference) made ~15 [E, h, w] float64 temporaries per direction, 3.5 s of a 24 s classical run.
#pragma once

#include <ATen/core/Tensor.h>

#include <vector>

namespace fslam::slam {

// The value of a pair too few of whose points stay in front of the camera (DROID-SLAM's 1000).
inline constexpr double kFarFrameDistance = 1000.0;

// poses [N, 7], disps [N, h, w], intrinsics [N, 4]; ii, jj [E] int64 host tensors → [E] float64 on the CPU.
at::Tensor frame_distance(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                          const at::Tensor& ii, const at::Tensor& jj, double beta, bool bidirectional);

}  // namespace fslam::slam
