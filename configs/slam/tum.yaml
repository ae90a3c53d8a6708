# fslam slam: TUM RGB-D (DROID-SLAM's test_tum.py settings; 256x320 is near its 240x320 and divides by 64 for the prior)
# Thresholds are in pixels of the 1/8 grid at this resolution (DROID-SLAM's values for the dataset).
input:
  stride: 2                 # test_tum.py: rgb images[::2], tracked, filled and evaluated
  height: 256
  width: 320
slam:
  buffer: 512
  warmup: 12
  keyframe_thresh: 2.0
  beta: 0.3
  motion_damping: 0.5       # test_tum.py --motion_damping 0.5
motion_filter:
  thresh: 1.5
frontend:
  window: 25
  radius: 2
  nms: 1
  thresh: 12.0
backend:
  radius: 2
  nms: 3
  thresh: 20.0
