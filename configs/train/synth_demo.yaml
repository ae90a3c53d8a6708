# A few minutes on a CPU: a small model run on `fslam synth` data at reduced resolution, to check an installation
# end to end (not a useful model). Make the data with:
#   fslam synth --output runs/synth_data --scenes 2 --frames 60 --width 320 --height 240
train:
  data_root: runs/synth_data
  output: runs/synth_demo
  steps: 20
  iterations: 3
  pct_start: 0.1
  anneal: linear             # the documented runs (docs/training.md) were measured with it
  checkpoint_every: 10
  log_every: 1
data:
  frames: 4
  height: 128
  width: 192
  min_flow: 2.0
  max_flow: 60.0
