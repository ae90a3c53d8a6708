fslam_add_test(NAME fslam_io_tests
  SOURCES config_test.cpp npy_test.cpp model_config_test.cpp model_file_test.cpp ply_test.cpp
          option_table_test.cpp
          cpu_block_cache_test.cpp
          depth_image_test.cpp
          torch_runtime_test.cpp
          training_checkpoint_test.cpp
  DEPS fslam_model_io fslam_geom fslam::opencv)
