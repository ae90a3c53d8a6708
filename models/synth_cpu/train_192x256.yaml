runtime:
  threads: 2
  device: auto
  seed: 0
  cpu_cache_mb: 512
train:
  data_root: runs/synth_cpu_data_256
  output: runs/synth_cpu_256_ts
  steps: 400
  batch: 1
  iterations: 6
  lr: 2.5e-4
  weight_decay: 1.0e-05
  optimizer: adamw
  ddp_gradients: per_rank
  amp: none
  pct_start: 0.05
  anneal: cos
  clip_norm: 2.5
  gamma: 0.9
  pose_weight: 10.0
  residual_weight: 0.01
  flow_weight: 0.05
  target_weight: 1.0
  restart_probability: 0.0
  initial_weights: runs/synth_cpu_ts/checkpoints/step_00001500.pt
  checkpoint_every: 25
  log_every: 10
  max_skipped_in_row: 20
  validate_every: 100
  validation_clips: 8
model:
  prior: none
  corr:
    radius: 3
    levels: 4
    scale: droid
  motion_clamp: 64.0
  fusion_blocks: 2
  gradient_gate: 0.01
  reliability:
    tau_edge: 5.0
    tau_node: 5.0
  ba:
    steps: 2
    ep: 0.1
    lm: 0.0001
    eta_factor: 0.25
    fixed_poses: 2
    use_geometry: true
    geometry_tau: 1.0
    weight_scale: 0.001
    min_disp: 0.001
    implementation: torch
  prior_weights: ""
data:
  frames: 6
  height: 192
  width: 256
  min_flow: 4.0
  max_flow: 48.0
  augment: true
  normalize_by_quantile: false
  still_probability: 0.1
  depth_scale: 5.0
  workers: 1
  queue: 4
