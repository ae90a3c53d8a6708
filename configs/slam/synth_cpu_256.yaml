# fslam slam --flow-source network with the model of configs/train/synth_cpu_256.yaml: the working resolution it
# was trained at, 192x256 (a 24x32 grid). Only what differs from the defaults (DROID-SLAM's demo.py at 384x512):
# - thresholds are in grid pixels, so demo.yaml's are scaled by 256/512 = 0.5 to stand for the same motion;
# - the depth damping: DROID-SLAM's inference multiplies the network's eta by 0.2 (droid_slam/factor_graph.py,
#   FactorGraph.update); its data term falls with the grid focal length squared, so at grid focal 16 instead of 32
#   the factor is 0.2 * (16/32)^2 = 0.05, the training config's eta_factor 1/4 times DROID's 0.2.
input:
  height: 192
  width: 256
slam:
  motion_thresh: 1.2        # 2.4 * 0.5
  keyframe_thresh: 2.0      # 4.0 * 0.5
frontend:
  proximity:
    thresh: 8.0             # 16.0 * 0.5
  ba:
    eta_factor: 0.05
backend:
  proximity:
    thresh: 11.0            # 22.0 * 0.5
  ba:
    eta_factor: 0.05
filler:
  ba:
    eta_factor: 0.05
