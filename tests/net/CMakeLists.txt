# Network layer tests. One source per line so that additions are one-line edits.
fslam_add_test(NAME fslam_net_tests
  SOURCES
    feature_pca_test.cpp
    hybrid_flow_net_test.cpp
    stage_profiler_test.cpp
    update_operator_test.cpp
  DEPS fslam_net_benchmark)

# The frozen prior branch (FoundationStereo FeatureNet / ContextNet): its own binary.
fslam_add_test(NAME fslam_net_prior_tests
  SOURCES
    prior_test_support.cpp
    prior_keys_test.cpp
    prior_parity_test.cpp
    prior_branch_test.cpp
    prior_reduced_precision_test.cpp
    prior_weights_test.cpp
  DEPS fslam_net)
target_compile_definitions(fslam_net_prior_tests PRIVATE FSLAM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
