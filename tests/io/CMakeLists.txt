fslam_add_test(NAME fslam_io_tests
  SOURCES config_test.cpp atomic_file_test.cpp npy_test.cpp
  DEPS fslam_io)
