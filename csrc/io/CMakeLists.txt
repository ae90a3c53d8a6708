fslam_add_library(NAME fslam_io
  SOURCES atomic_file.cpp config.cpp runtime.cpp torch_runtime.cpp cpu_block_cache.cpp npy.cpp model_config.cpp model_file.cpp ply.cpp depth_image.cpp
  DEPS fslam_torch fslam_net
  PRIVATE_DEPS yaml-cpp fslam::opencv)
fslam_use_spdlog(fslam_io)
