# Correlation layer (core: LibTorch only). CUDA kernels: fslam_add_cuda_kernels (cmake/FslamTargets.cmake).
fslam_add_library(NAME fslam_corr
  SOURCES corr_options.cpp corr_block.cpp corr_lookup.cpp alt_corr_block.cpp corr_reference.cpp corr_dispatch.cpp
          corr_cuda_dispatch.cpp corr_cpu_kernels.cpp
  DEPS fslam_torch fslam_device)

fslam_add_cuda_kernels(LIBRARY fslam_corr DEFINE FSLAM_CORR_WITH_CUDA SOURCES corr_cuda_kernels.cu)

# The benchmark (`fslam bench corr`, fslam_corr_bench): its own library, outside the production one.
fslam_add_library(NAME fslam_corr_benchmark SOURCES corr_benchmark.cpp DEPS fslam_corr)
# On CUDA it waits for the device before reading the clock and reads the CUDA allocator's peak (without the
# definition a CUDA timing would stop before the kernels ran).
if(FSLAM_WITH_CUDA)
  target_compile_definitions(fslam_corr_benchmark PRIVATE FSLAM_CORR_WITH_CUDA=1)
endif()

# Core-only benchmark program (no CLI11): `fslam_corr_bench [--device cpu|cuda] [--edges 18,48] ...`.
add_executable(fslam_corr_bench corr_bench_main.cpp)
target_link_libraries(fslam_corr_bench PRIVATE fslam_corr_benchmark)
fslam_setup_target(fslam_corr_bench)
