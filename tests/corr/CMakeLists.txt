fslam_add_test(NAME fslam_corr_tests
  SOURCES corr_lookup_test.cpp corr_block_test.cpp alt_corr_test.cpp corr_cuda_test.cpp
  DEPS fslam_corr)
