# fslam slam --flow-source classical: OpenCV's DIS optical flow instead of a network (docs/slam.md, "The classical
# flow source"). Only what differs from the defaults (demo.yaml's, DROID-SLAM's demo.py at 384x512) is listed.
# The working resolution is 240x320, where DIS and the CPU BA keep up with a video; the grid is 30x40 instead of
# 48x64, so the demo's thresholds (grid px) are scaled by 320/512 = 0.625 to stand for the same motion.
input:
  height: 240
  width: 320
slam:
  motion_thresh: 1.5        # 2.4 * 0.625
  keyframe_thresh: 2.5      # 4.0 * 0.625
frontend:
  proximity:
    thresh: 10.0            # 16.0 * 0.625
backend:
  proximity:
    thresh: 13.75           # 22.0 * 0.625
filler:
  from_next_keyframe: false # one flow per non-keyframe, from the keyframe before it (docs/slam.md, "Filler edges")
