fslam_add_library(NAME fslam_io
  SOURCES atomic_file.cpp config.cpp runtime.cpp npy.cpp
  DEPS fslam_torch
  PRIVATE_DEPS yaml-cpp)
fslam_use_spdlog(fslam_io)
