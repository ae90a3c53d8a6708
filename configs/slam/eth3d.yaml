# fslam slam: ETH3D SLAM with the values of DROID-SLAM's evaluation_scripts/test_eth3d.py (HEAD). That script runs
# RGB-D: image_stream(use_depth=True) reads depth/*.png / 5000 and passes it to droid.track; fslam slam is monocular,
# so this config copies the script's other values, and its results compare with monocular figures, not with that
# script's. Only what differs from the defaults is listed (`fslam config --for slam` prints them all); the script's
# other values are the defaults (--warmup 8 --frontend_radius 2 --frontend_nms 1 --frontend_thresh 16.0
# --backend_radius 2 --backend_nms 3 --backend_thresh 22.0, 384x512). Thresholds are in pixels of the 1/8 grid at
# this resolution.
input:
  resize: area              # h1 = int(h0·sqrt(384·512 / (h0·w0))), w1 likewise, image[:h1 - h1%8, :w1 - w1%8]:
                            #   the aspect ratio and field of view kept (739x458 -> 560x344; the prior pads 344
                            #   rows to 384 at its input, docs/prior.md)
slam:
  buffer: 1024              # --buffer 1024
  keyframe_thresh: 3.5      # --keyframe_thresh 3.5
  beta: 0.5                 # --beta 0.5
  motion_damping: 0.5       # --motion_damping 0.5
  motion_thresh: 2.0        # --filter_thresh 2.0
frontend:
  window: 20                # --frontend_window 20
