fslam_add_test(NAME fslam_device_tests SOURCES cuda_device_test.cpp host_read_test.cpp upload_test.cpp value_check_test.cpp
               DEPS fslam_device)
