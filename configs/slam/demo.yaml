# fslam slam: image folders, videos and scripts/demo.sh, DROID-SLAM's demo.py (HEAD). Only what differs from the
# defaults is listed (`fslam config --for slam` prints them all): the defaults are demo.py's values already
# (--buffer 512 --warmup 8 --keyframe_thresh 4.0 --beta 0.3 --filter_thresh 2.4 --frontend_window 25
# --frontend_radius 2 --frontend_nms 1 --frontend_thresh 16.0 --backend_radius 2 --backend_nms 3
# --backend_thresh 22.0, 384x512). Thresholds are in pixels of the 1/8 grid at this resolution.
input:
  resize: area              # h1 = int(h0·sqrt(384·512 / (h0·w0))), w1 likewise, cropped to /8 (640x480 -> 512x384)
                            # stride: demo.py --stride 3; 1 here (a video's rate is the user's choice: input.stride)
