# BA layer (core: LibTorch + Eigen). CUDA kernels: fslam_add_cuda_kernels (cmake/FslamTargets.cmake).
fslam_add_library(NAME fslam_ba
  SOURCES options.cpp residuals.cpp system_layout.cpp system_assembly.cpp step_solve.cpp fused_cpu.cpp edge_terms_cpu.cpp row_dots.cpp
          fused_linearize.cpp fused_direct_cpu.cpp ba_dispatch.cpp ba_cuda_dispatch.cpp bundle_adjustment.cpp reliability.cpp
  DEPS fslam_geom fslam_torch Eigen3::Eigen)

fslam_add_cuda_kernels(LIBRARY fslam_ba DEFINE FSLAM_BA_WITH_CUDA SOURCES ba_cuda_kernels.cu)

# The benchmark (`fslam bench ba`, fslam_ba_bench): its own library, outside the production one.
fslam_add_library(NAME fslam_ba_benchmark SOURCES ba_benchmark.cpp DEPS fslam_ba)

# Core-only benchmark program (no CLI11): `fslam_ba_bench [--device cpu|cuda] [--keyframes 8,32] ...`.
add_executable(fslam_ba_bench ba_bench_main.cpp)
target_link_libraries(fslam_ba_bench PRIVATE fslam_ba_benchmark)
fslam_setup_target(fslam_ba_bench)
