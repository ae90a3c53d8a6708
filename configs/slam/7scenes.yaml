# fslam slam: 7-Scenes. DROID-SLAM has no script for it: test_tum.py's values (a similar hand-held 640x480 camera),
# at its 240x320 size without the border crop (7-Scenes images are not undistorted, so they have no black border).
# Thresholds are in pixels of the 1/8 grid at this resolution.
input:
  height: 240               # test_tum.py image_size [240, 320]; 640x480 scales to it exactly
  width: 320
slam:
  buffer: 512               # test_tum.py --buffer 512
  warmup: 12                # --warmup 12
  keyframe_thresh: 2.0      # --keyframe_thresh 2.0
  beta: 0.3                 # --beta 0.3
  motion_damping: 0.5       # --motion_damping 0.5
motion_filter:
  thresh: 1.5               # --filter_thresh 1.5
frontend:
  window: 25                # --frontend_window 25
  radius: 2                 # --frontend_radius 2
  nms: 1                    # --frontend_nms 1
  thresh: 12.0              # --frontend_thresh 12.0
backend:
  radius: 2                 # --backend_radius 2
  nms: 3                    # --backend_nms 3
  thresh: 20.0              # --backend_thresh 20.0
