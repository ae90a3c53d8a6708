# fslam slam: EuRoC MAV (DROID-SLAM's test_euroc.py settings and 320x512 resolution)
# Thresholds are in pixels of the 1/8 grid at this resolution (DROID-SLAM's values for the dataset).
input:
  height: 320
  width: 512
slam:
  track_stride: 2           # test_euroc.py: track images[::2], fill and evaluate every frame
  buffer: 512
  warmup: 15
  keyframe_thresh: 3.0
  beta: 0.3
motion_filter:
  thresh: 2.4
frontend:
  window: 20
  radius: 2
  nms: 1
  thresh: 17.5
backend:
  radius: 2
  nms: 2
  thresh: 24.0
