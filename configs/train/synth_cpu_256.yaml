# The CPU recipe at 192x256 (issue 29): a second stage after configs/train/synth_cpu.yaml (96x128), started from
# its weights with train.initial_weights. At 96x128 (a 12x16 grid) even the classical source's DIS flow does not
# track (docs/training.md): SLAM needs the finer grid. 6-frame clips as the paper, prior none (docs/training.md).
# Make the data (200 rooms at 320x240, cropped to 192x256 after the random resize; scenes 30 and 31, the same
# rooms as synth_cpu.yaml's held-out ones, are held out for validation) with:
#   fslam synth --output runs/synth_cpu_data_256 --scenes 200 --frames 40 --width 320 --height 240
#   printf 'synth_030\nsynth_031\n' > runs/synth_cpu_data_256/validation.txt
# and train with:
#   fslam train --config configs/train/synth_cpu_256.yaml \
#     train.initial_weights=runs/synth_cpu/checkpoints/step_00001500.pt   (the end of a synth_cpu.yaml run)
# Its step 400 (from the target-loss run of synth_cpu.yaml) is the shipped models/synth_cpu/model.fslam; the card
# there has the numbers.
train:
  data_root: runs/synth_cpu_data_256
  output: runs/synth_cpu_256
  steps: 400
  iterations: 6
  lr: 2.5e-4
  pct_start: 0.05
  restart_probability: 0.0   # one run per step: more steps per CPU hour
  target_weight: 1.0         # as synth_cpu.yaml
  checkpoint_every: 25
  validate_every: 100
data:
  height: 192
  width: 256
  # DROID-SLAM's flow range between clip frames (8 to 96 px at TartanAir's native 640 width), at the data's 320.
  min_flow: 4.0
  max_flow: 48.0
  still_probability: 0.1     # as synth_cpu.yaml
  workers: 1
  queue: 4
model:
  ba:
    # DROID-SLAM's depth damping eta is tuned to its grid focal length 32; the depth block's data term falls with
    # the grid focal length squared, so at 192x256 (grid focal 16) eta is scaled by (16/32)^2 = 1/4.
    eta_factor: 0.25
