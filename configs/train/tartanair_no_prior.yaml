# The paper's recipe without the foundation prior (configs/train/tartanair.yaml with model.prior: none): the
# ablation row, a DROID-SLAM-style flow network with the Bi-Consistent BA. Set train.data_root to the TartanAir root.
train:
  data_root: ""
  output: runs/tartanair_no_prior
  steps: 300000
  batch: 1
  iterations: 15
  lr: 3.5e-4
  weight_decay: 1.0e-5
  optimizer: adamw
  anneal: cos
  ddp_gradients: per_rank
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
