# Atomic writes need nothing but the standard library: a library of their own, so that fslam_eval (no LibTorch)
# writes its results the same way.
add_library(fslam_atomic_file STATIC atomic_file.cpp)
target_include_directories(fslam_atomic_file PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_compile_options(fslam_atomic_file PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${FSLAM_WARNINGS}>)

fslam_add_library(NAME fslam_io
  SOURCES config.cpp runtime.cpp torch_runtime.cpp cpu_block_cache.cpp npy.cpp model_config.cpp model_file.cpp archive_file.cpp training_checkpoint.cpp ply.cpp depth_image.cpp
  DEPS fslam_torch fslam_net fslam_base
  PRIVATE_DEPS yaml-cpp fslam::opencv)
fslam_use_spdlog(fslam_io)
