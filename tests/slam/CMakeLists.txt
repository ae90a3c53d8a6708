# SLAM layer tests. One source per line.
fslam_add_test(NAME fslam_slam_tests
  SOURCES
    classical_flow_source_test.cpp
    host_sync_test.cpp
    keyframe_buffer_test.cpp
    option_tables_test.cpp
    point_cloud_test.cpp
    robust_reweighting_test.cpp
    slam_benchmark_test.cpp
    slam_outputs_test.cpp
    slam_parts_test.cpp
    slam_run_test.cpp
    slam_system_test.cpp
  DEPS fslam_slam fslam_slam_benchmark fslam_data)
# The issue's 300-frame oracle check (a few minutes on 2 cores).
fslam_add_test(NAME fslam_slam_long_tests
  SOURCES
    slam_long_test.cpp
  DEPS fslam_slam fslam_data
  LABELS long)
