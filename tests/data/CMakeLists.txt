fslam_add_test(NAME fslam_data_tests
  SOURCES readers_test.cpp live_stream_test.cpp synth_test.cpp synth_layouts_test.cpp tartanair_dataset_test.cpp
  DEPS fslam_data fslam_eval)
target_include_directories(fslam_data_tests PRIVATE ${PROJECT_SOURCE_DIR}/csrc/data)
