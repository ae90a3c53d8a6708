# fslam slam: TartanAir, DROID-SLAM's evaluation_scripts/test_tartanair.py (HEAD): every key below is its value.
# Thresholds are in pixels of the 1/8 grid at this resolution.
input:
  height: 384               # image_size [384, 512]: cv2.resize from 640x480 (the same aspect ratio)
  width: 512
  resize: stretch
slam:
  buffer: 1000              # --buffer 1000
  warmup: 12                # --warmup 12
  keyframe_thresh: 3.0      # --keyframe_thresh 3.0
  beta: 0.3                 # --beta 0.3
  motion_damping: 0.5       # --motion_damping 0.5
motion_filter:
  thresh: 2.5               # --filter_thresh 2.5
frontend:
  window: 20                # --frontend_window 20
  radius: 1                 # --frontend_radius 1
  nms: 1                    # --frontend_nms 1
  thresh: 15.0              # --frontend_thresh 15
backend:
  radius: 2                 # --backend_radius 2
  nms: 3                    # --backend_nms 3
  thresh: 20.0              # --backend_thresh 20.0
