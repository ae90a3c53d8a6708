# fslam_base: the foundation layer under io, data, eval and slam — poses, trajectories, text tables and the file
# formats, each read and written in one place. Standard library + Eigen (yaml-cpp privately, for EuRoC sensor.yaml);
# no LibTorch.
fslam_add_library(NAME fslam_base WITHOUT_TORCH
  SOURCES rigid3.cpp text_table.cpp trajectory.cpp trajectory_io.cpp euroc_sensor.cpp ply.cpp
    json_value.cpp run_stats.cpp dataset_registry.cpp
  DEPS Eigen3::Eigen fslam_atomic_file
  PRIVATE_DEPS yaml-cpp)
