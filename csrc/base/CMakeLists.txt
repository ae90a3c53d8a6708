# Atomic writes (temporary file + rename) need nothing but the standard library: a library of their own, under
# fslam_base and everything else that writes a file.
add_library(fslam_atomic_file STATIC atomic_file.cpp)
target_include_directories(fslam_atomic_file PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_compile_options(fslam_atomic_file PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${FSLAM_WARNINGS}>)

# fslam_base: the foundation layer under io, data, eval and slam — poses, trajectories, text tables and the file
# formats, each read and written in one place. Standard library + Eigen (yaml-cpp privately, for EuRoC sensor.yaml);
# no LibTorch.
fslam_add_library(NAME fslam_base WITHOUT_TORCH
  SOURCES rigid3.cpp text_table.cpp trajectory.cpp trajectory_io.cpp euroc_sensor.cpp ply.cpp
    json_value.cpp run_stats_file.cpp run_folder.cpp dataset_registry.cpp
  DEPS Eigen3::Eigen fslam_atomic_file fslam_run_stats
  PRIVATE_DEPS yaml-cpp)
