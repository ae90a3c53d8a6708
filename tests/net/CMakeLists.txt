# Network layer tests. One source per line so that additions are one-line edits.
fslam_add_test(NAME fslam_net_tests
  SOURCES
    update_operator_test.cpp
  DEPS fslam_net)
