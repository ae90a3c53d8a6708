# fslam slam: ETH3D SLAM, DROID-SLAM's evaluation_scripts/test_eth3d.py (HEAD): every key below is its value.
# Thresholds are in pixels of the 1/8 grid at this resolution.
input:
  resize: area              # h1 = int(h0·sqrt(384·512 / (h0·w0))), w1 likewise, image[:h1 - h1%8, :w1 - w1%8]:
  height: 384               #   the aspect ratio and field of view kept (739x458 -> 560x344; the prior pads 344
  width: 512                #   rows to 384 at its input, docs/prior.md)
slam:
  buffer: 1024              # --buffer 1024
  warmup: 8                 # --warmup 8
  keyframe_thresh: 3.5      # --keyframe_thresh 3.5
  beta: 0.5                 # --beta 0.5
  motion_damping: 0.5       # --motion_damping 0.5
motion_filter:
  thresh: 2.0               # --filter_thresh 2.0
frontend:
  window: 20                # --frontend_window 20
  radius: 2                 # --frontend_radius 2
  nms: 1                    # --frontend_nms 1
  thresh: 16.0              # --frontend_thresh 16.0
backend:
  radius: 2                 # --backend_radius 2
  nms: 3                    # --backend_nms 3
  thresh: 22.0              # --backend_thresh 22.0
