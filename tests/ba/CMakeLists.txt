fslam_add_test(NAME fslam_ba_tests
  SOURCES residuals_test.cpp bundle_adjustment_test.cpp reliability_test.cpp fused_cuda_test.cpp ba_benchmark_test.cpp
  DEPS fslam_ba fslam_ba_benchmark)
# The layer's private headers (csrc/ba: residuals, system layout and assembly, step solve, the fused
# implementation's per-edge terms) are tested directly.
target_include_directories(fslam_ba_tests PRIVATE ${PROJECT_SOURCE_DIR}/csrc/ba)
