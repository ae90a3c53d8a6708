# FoundationSLAM's training recipe (the paper, § Experiments; DESIGN.md §5): the Hybrid Flow Network with the
# frozen FoundationStereo prior, 6-frame TartanAir clips at 384×512 with the 18 edges |i − j| ≤ 2, 15 update
# iterations, AdamW (lr 3.5e-4, weight decay 1e-5) with a one-cycle schedule over 300k steps, batch 1 per GPU on
# 8 GPUs (`fslam train --config configs/train/tartanair.yaml --nproc 8`).
# Required: train.data_root (the TartanAir root) and model.prior_weights (tools/convert_foundationstereo.py's
# output from the official checkpoint, which NVIDIA licenses for non-commercial use; fslam ships no weights).
# Without the prior (a DROID-SLAM-style network, the paper's ablation): configs/train/tartanair_no_prior.yaml.
train:
  data_root: ""
  output: runs/tartanair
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
  prior: foundationstereo
  prior_weights: ""
data:
  frames: 6
  height: 384
  width: 512
  min_flow: 8.0
  max_flow: 96.0
  workers: 4
