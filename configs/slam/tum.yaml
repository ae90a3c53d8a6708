# fslam slam: TUM RGB-D, DROID-SLAM's evaluation_scripts/test_tum.py (HEAD). Only what differs from the defaults is
# listed (`fslam config --for slam` prints them all); test_tum.py's other values are the defaults (--buffer 512
# --beta 0.3 --frontend_window 25 --frontend_radius 2 --frontend_nms 1 --backend_radius 2 --backend_nms 3).
# Thresholds are in pixels of the 1/8 grid at this resolution.
input:
  stride: 2                 # images_list[::2]: tracked, filled and evaluated
  height: 240               # image_size [240, 320]: cv2.resize to 352x256, then image[:, 8:-8, 16:-16]
  width: 320                #   (the prior pads 240 rows to 256 at its input, docs/prior.md)
  resize: stretch           # cv2.resize(image, (320+32, 240+16)) ignores the aspect ratio
  crop_y: 8                 # the undistortion's black border: 8 rows, 16 columns at each side
  crop_x: 16
                            # undistortion: cv2.undistort(image, K_l, d_l) to the same K (the reader's default;
                            #   ours takes the freiburg1/2/3 calibration of the sequence, test_tum.py fr1's)
slam:
  warmup: 12                # --warmup 12
  keyframe_thresh: 2.0      # --keyframe_thresh 2.0
  motion_damping: 0.5       # --motion_damping 0.5
  motion_thresh: 1.5        # --filter_thresh 1.5
frontend:
  proximity:
    thresh: 12.0            # --frontend_thresh 12.0
backend:
  proximity:
    thresh: 20.0            # --backend_thresh 20.0
