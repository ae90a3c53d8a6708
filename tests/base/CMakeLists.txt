# fslam_base_tests: without LibTorch, like fslam_base (base_test_support.h serves fslam_eval_tests too).
add_executable(fslam_base_tests
  $<TARGET_OBJECTS:fslam_test_main>
  atomic_file_test.cpp
  rigid3_test.cpp
  run_folder_test.cpp
  text_table_test.cpp
  trajectory_io_test.cpp
  euroc_sensor_test.cpp
  ply_test.cpp
  json_value_test.cpp
  run_stats_file_test.cpp
  dataset_registry_test.cpp)
target_link_libraries(fslam_base_tests PRIVATE fslam_base GTest::gtest)
target_include_directories(fslam_base_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/support)
fslam_setup_target(fslam_base_tests WITHOUT_TORCH)
fslam_add_test_suites(TARGET fslam_base_tests LABELS unit ENVIRONMENT "FSLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
