fslam_add_library(NAME fslam_ba
  SOURCES options.cpp residuals.cpp normal_equations.cpp fused_cpu.cpp fused_linearize_cpu.cpp bundle_adjustment.cpp reliability.cpp ba_benchmark.cpp
  DEPS fslam_geom fslam_torch Eigen3::Eigen)
