fslam_add_library(NAME fslam_io
  SOURCES config.cpp runtime.cpp torch_runtime.cpp cpu_block_cache.cpp npy.cpp archive_file.cpp training_checkpoint.cpp ply.cpp depth_image.cpp
  DEPS fslam_torch fslam_base
  PRIVATE_DEPS yaml-cpp fslam::opencv)
fslam_use_spdlog(fslam_io)

# The model files: the `model:` config section and the deployment file, the only part of io that needs the network
# (so that data, eval and the results reader link no network).
fslam_add_library(NAME fslam_model_io
  SOURCES model_config.cpp model_file.cpp
  DEPS fslam_io fslam_net
  PRIVATE_DEPS yaml-cpp)
