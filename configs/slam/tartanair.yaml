# fslam slam: TartanAir (DROID-SLAM's test_tartanair.py settings and 384x512 resolution)
# Thresholds are in pixels of the 1/8 grid at this resolution (DROID-SLAM's values for the dataset).
input:
  height: 384
  width: 512
slam:
  buffer: 1000
  warmup: 12
  keyframe_thresh: 3.0
  beta: 0.3
  motion_damping: 0.5       # test_tartanair.py --motion_damping 0.5
motion_filter:
  thresh: 2.5
frontend:
  window: 20
  radius: 1
  nms: 1
  thresh: 15.0
backend:
  radius: 2
  nms: 3
  thresh: 20.0
