# Network layer (core: LibTorch only). One source per line so that additions are one-line edits.
fslam_add_library(NAME fslam_net
  SOURCES
    conv_gru.cpp
    convex_upsample.cpp
    descriptor_fusion.cpp
    gradient_gate.cpp
    hybrid_flow_net.cpp
    residual_encoder.cpp
    update_operator.cpp
    prior/context_net.cpp
    prior/dinov2.cpp
    prior/edgenext.cpp
    prior/feature_net.cpp
    prior/layers.cpp
    prior/prior_branch.cpp
    prior/prior_weights.cpp
  DEPS fslam_torch fslam_geom fslam_corr fslam_ba)
