# fslam slam: TartanAir, DROID-SLAM's evaluation_scripts/test_tartanair.py (HEAD). Only what differs from the
# defaults is listed (`fslam config --for slam` prints them all); test_tartanair.py's other values are the defaults
# (--beta 0.3 --frontend_nms 1 --backend_radius 2 --backend_nms 3, 384x512). Thresholds are in pixels of the 1/8 grid
# at this resolution.
input:
  resize: stretch           # image_size [384, 512]: cv2.resize from 640x480 (the same aspect ratio)
slam:
  buffer: 1000              # --buffer 1000
  warmup: 12                # --warmup 12
  keyframe_thresh: 3.0      # --keyframe_thresh 3.0
  motion_damping: 0.5       # --motion_damping 0.5
  motion_thresh: 2.5        # --filter_thresh 2.5
frontend:
  window: 20                # --frontend_window 20
  proximity:
    radius: 1               # --frontend_radius 1
    thresh: 15.0            # --frontend_thresh 15
backend:
  proximity:
    thresh: 20.0            # --backend_thresh 20.0
