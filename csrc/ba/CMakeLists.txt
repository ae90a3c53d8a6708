# BA layer (core: LibTorch + Eigen). CUDA kernels: fslam_add_cuda_kernels (cmake/FslamTargets.cmake).
fslam_add_library(NAME fslam_ba
  SOURCES options.cpp residuals.cpp normal_equations.cpp fused_cpu.cpp fused_linearize.cpp fused_cuda.cpp
          bundle_adjustment.cpp reliability.cpp ba_benchmark.cpp
  DEPS fslam_geom fslam_torch Eigen3::Eigen)

fslam_add_cuda_kernels(LIBRARY fslam_ba DEFINE FSLAM_BA_WITH_CUDA SOURCES ba_cuda_kernels.cu)

# Core-only benchmark program (no CLI11): `fslam_ba_bench [--device cpu|cuda] [--keyframes 8,32] ...`.
add_executable(fslam_ba_bench ba_bench_main.cpp)
target_link_libraries(fslam_ba_bench PRIVATE fslam_ba)
fslam_setup_target(fslam_ba_bench)
