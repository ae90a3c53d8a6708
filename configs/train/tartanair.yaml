# Training on TartanAir as the paper (DESIGN.md §5): 6-frame clips at 384×512, 15 update iterations,
# AdamW + one-cycle (lr 3.5e-4, 300k steps). Set train.data_root to the TartanAir root.
train:
  data_root: ""
  output: runs/tartanair
  steps: 300000
  batch: 1
  iterations: 15
  lr: 3.5e-4
  checkpoint_every: 5000
  log_every: 50
model:
  prior: none
data:
  frames: 6
  height: 384
  width: 512
  min_flow: 8.0
  max_flow: 96.0
  workers: 4
