# fslam slam: 7-Scenes. DROID-SLAM has no script for it: test_tum.py's values (a similar hand-held 640x480 camera),
# at its 240x320 size without the border crop (7-Scenes images are not undistorted, so they have no black border).
# Only what differs from the defaults is listed (`fslam config --for slam` prints them all); test_tum.py's other
# values are the defaults (--buffer 512 --beta 0.3 --frontend_window 25 --frontend_radius 2 --frontend_nms 1
# --backend_radius 2 --backend_nms 3). Thresholds are in pixels of the 1/8 grid at this resolution.
input:
  height: 240               # test_tum.py image_size [240, 320]; 640x480 scales to it exactly
  width: 320
slam:
  warmup: 12                # --warmup 12
  keyframe_thresh: 2.0      # --keyframe_thresh 2.0
  motion_damping: 0.5       # --motion_damping 0.5
  motion_thresh: 1.5        # --filter_thresh 1.5
frontend:
  proximity:
    thresh: 12.0            # --frontend_thresh 12.0
backend:
  proximity:
    thresh: 20.0            # --backend_thresh 20.0
