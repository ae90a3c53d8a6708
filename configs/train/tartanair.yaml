# FoundationSLAM's training recipe (the paper, § Experiments; DESIGN.md §5): the Hybrid Flow Network with the
# frozen FoundationStereo prior, 6-frame TartanAir clips at 384×512 with the 18 edges |i − j| ≤ 2, 15 update
# iterations, AdamW (lr 3.5e-4, weight decay 1e-5) with a cosine one-cycle schedule over 300k steps, batch 1 per GPU
# on 8 GPUs. Those are the defaults (`fslam config --for train` prints them all); only what differs is listed.
# Required on the command line: train.data_root (the TartanAir root) and model.prior_weights
# (tools/convert_foundationstereo.py's output from the official checkpoint, which NVIDIA licenses for
# non-commercial use; fslam ships no weights):
#   fslam train --config configs/train/tartanair.yaml --nproc 8 train.data_root=DIR model.prior_weights=FILE
# Without the prior (a DROID-SLAM-style network, the paper's ablation): configs/train/tartanair_no_prior.yaml.
train:
  output: runs/tartanair
  checkpoint_every: 5000
  log_every: 50
model:
  prior: foundationstereo
data:
  workers: 4
