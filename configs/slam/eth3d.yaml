# fslam slam: ETH3D SLAM (DROID-SLAM's test_eth3d.py settings; 384x512 as its area-preserving resize)
# Thresholds are in pixels of the 1/8 grid at this resolution (DROID-SLAM's values for the dataset).
input:
  height: 384
  width: 512
slam:
  buffer: 1024
  warmup: 8
  keyframe_thresh: 3.5
  beta: 0.5
  motion_damping: 0.5       # test_eth3d.py --motion_damping 0.5
motion_filter:
  thresh: 2.0
frontend:
  window: 20
  radius: 2
  nms: 1
  thresh: 16.0
backend:
  radius: 2
  nms: 3
  thresh: 22.0
