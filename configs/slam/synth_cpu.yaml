# fslam slam --flow-source network with a model of configs/train/synth_cpu.yaml (none shipped: issue 29): the working
# resolution is the one it was trained at, 96x128, where the 1/8 grid is 12x16 instead of demo.yaml's 48x64. Only
# what differs from the defaults (DROID-SLAM's demo.py at 384x512) is listed:
# - thresholds are in grid pixels, so demo.yaml's are scaled by 128/512 = 0.25 to stand for the same motion;
# - the depth damping: DROID-SLAM's inference multiplies the network's eta by 0.2 (droid_slam/factor_graph.py,
#   FactorGraph.update: damping = .2 * self.damping[...]); its data term falls with the grid focal length squared,
#   so at grid focal 8 instead of 32 the factor is 0.2 * (8/32)^2 = 0.0125, the training config's eta_factor 1/16
#   times DROID's 0.2.
input:
  height: 96
  width: 128
slam:
  motion_thresh: 0.6        # 2.4 * 0.25
  keyframe_thresh: 1.0      # 4.0 * 0.25
frontend:
  proximity:
    thresh: 4.0             # 16.0 * 0.25
  ba:
    eta_factor: 0.0125
backend:
  proximity:
    thresh: 5.5             # 22.0 * 0.25
  ba:
    eta_factor: 0.0125
filler:
  ba:
    eta_factor: 0.0125
