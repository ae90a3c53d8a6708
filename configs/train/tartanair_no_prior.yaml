# The paper's recipe without the foundation prior (configs/train/tartanair.yaml with the default model.prior: none):
# the ablation row, a DROID-SLAM-style flow network with the Bi-Consistent BA. Only what differs from the defaults is
# listed (`fslam config --for train` prints them all). Required on the command line: train.data_root (the TartanAir
# root).
train:
  output: runs/tartanair_no_prior
  checkpoint_every: 5000
  log_every: 50
data:
  workers: 4
