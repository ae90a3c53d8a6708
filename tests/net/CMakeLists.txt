# Network layer tests. One source per line so that additions are one-line edits.
fslam_add_test(NAME fslam_net_tests
  SOURCES
    convolution_flops_test.cpp
    feature_pca_test.cpp
    hybrid_flow_net_test.cpp
    stage_profiler_test.cpp
    update_operator_test.cpp
  DEPS fslam_net_benchmark)

# The prior tests' reference files and random inputs, shared with tests/cli (compiled once).
add_library(fslam_prior_test_support STATIC prior_test_support.cpp)
target_link_libraries(fslam_prior_test_support PUBLIC fslam_net fslam_test_support)
target_include_directories(fslam_prior_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
fslam_setup_target(fslam_prior_test_support)

# The frozen prior branch (FoundationStereo FeatureNet / ContextNet): its own binary.
fslam_add_test(NAME fslam_net_prior_tests
  SOURCES
    prior_keys_test.cpp
    prior_parity_test.cpp
    prior_branch_test.cpp
    prior_reduced_precision_test.cpp
    prior_weights_test.cpp
  DEPS fslam_prior_test_support)
target_compile_definitions(fslam_net_prior_tests PRIVATE FSLAM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
