fslam_add_test(NAME fslam_ba_tests
  SOURCES residuals_test.cpp bundle_adjustment_test.cpp reliability_test.cpp
  DEPS fslam_ba)
