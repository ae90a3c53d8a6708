# The CPU recipe (issue 29): 6-frame clips as the paper at 96×128 on `fslam synth` data, for a 2-core CPU.
# docs/training.md ("Does it learn", "The target loss") has the measured runs: 1500 steps in 65 min on a 2-core Zen 5
# track held-out sequences at 96x128 as well as DIS does there (3-9 % of the path), not within the 2 % that a shipped
# model needs; its weights start configs/train/synth_cpu_256.yaml. Make the data (400 rooms; scenes 30 and 31 are
# held out for validation) with:
#   fslam synth --output runs/synth_cpu_data --scenes 400 --frames 40 --width 160 --height 120
#   printf 'synth_030\nsynth_031\n' > runs/synth_cpu_data/validation.txt
# 32 scenes are too few: after 300 steps on 30 of them the validation on two training scenes had improved by a
# third (rotation 5.57 -> 3.70 deg) and on the two held-out ones not at all (6.36 -> 6.29 deg).
train:
  data_root: runs/synth_cpu_data
  output: runs/synth_cpu
  steps: 1500
  iterations: 6
  lr: 5.0e-4
  pct_start: 0.05
  restart_probability: 0.0   # one run per step: more steps per CPU hour
  # The update's flow supervised directly on every edge (not one of DROID-SLAM's losses; docs/training.md "The target
  # loss"): at step 300 the validation rotation error 3.64 deg against 6.17 without it.
  target_weight: 1.0
  checkpoint_every: 50
  validate_every: 100
data:
  height: 96
  width: 128
  min_flow: 1.0
  max_flow: 40.0
  # One clip in ten shows a frame twice: the first update learns that no motion reads as none (the motion filter's
  # offset at zero motion, docs/training.md "Still clips").
  still_probability: 0.1
  workers: 1
  queue: 4
model:
  ba:
    # DROID-SLAM's depth damping η is tuned to its 48×64 grid (grid focal length 32); the depth block's data term
    # falls with the grid focal length squared, so at 96×128 (grid focal 8) η is scaled by (8/32)² = 1/16.
    eta_factor: 0.0625
