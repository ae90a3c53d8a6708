# A small-resolution run on `fslam synth` data that shows learning within about an hour on a 2-core CPU
# (docs/training.md has the measured numbers). Make the data (the last scene is held out for validation) with:
#   fslam synth --output runs/synthetic_small_data --scenes 6 --frames 80 --width 160 --height 120
#   echo synth_005 > runs/synthetic_small_data/validation.txt
train:
  data_root: runs/synthetic_small_data
  output: runs/synthetic_small
  steps: 150
  iterations: 3
  lr: 5.0e-4
  pct_start: 0.05
  anneal: linear             # the documented runs (docs/training.md) were measured with it
  restart_probability: 0.0   # one run per step: more steps in the hour
  checkpoint_every: 25
  log_every: 5
  validate_every: 25
  validation_clips: 4
data:
  frames: 4
  height: 96
  width: 128
  min_flow: 1.0
  max_flow: 40.0
  workers: 1
  queue: 4
