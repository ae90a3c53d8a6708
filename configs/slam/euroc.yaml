# fslam slam: EuRoC MAV, DROID-SLAM's evaluation_scripts/test_euroc.py (HEAD). Only what differs from the defaults
# is listed (`fslam config --for slam` prints them all); test_euroc.py's other values are the defaults (--buffer 512
# --beta 0.3 --filter_thresh 2.4 --frontend_radius 2 --frontend_nms 1 --backend_radius 2, width 512). Thresholds are
# in pixels of the 1/8 grid at this resolution.
input:
  height: 320               # image_size [320, 512]
  resize: stretch           # cv2.resize(image, (512, 320)) from 752x480 ignores the aspect ratio
  undistort_to: [435.2046959714599, 435.2046959714599, 367.4517211914062, 252.2008514404297]  # P_l
  rectification: [0.999966347530033, -0.001422739138722922, 0.008079580483432283,             # R_l: cv2.
                  0.001365741834644127, 0.9999741760894847, 0.007055629199258132,             #   initUndistort-
                  -0.008089410156878961, -0.007044357138835809, 0.9999424675829176]           #   RectifyMap
slam:
  track_stride: 2           # images[::2] tracked; every frame filled (droid.terminate(images)) and evaluated
  warmup: 15                # --warmup 15
  keyframe_thresh: 3.0      # --keyframe_thresh 3.0
                            # motion_damping: test_euroc.py has no flag, so the frontend's default 0 holds
frontend:
  window: 20                # --frontend_window 20
  proximity:
    thresh: 17.5            # --frontend_thresh 17.5
backend:
  proximity:
    nms: 2                  # --backend_nms 2
    thresh: 24.0            # --backend_thresh 24.0
