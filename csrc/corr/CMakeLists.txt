# Correlation layer (core: LibTorch only). CUDA kernels live in plain .cu files (no LibTorch headers): linked in
# when the LibTorch found has CUDA, otherwise compiled by nvcc (when present) as a compile check only.
fslam_add_library(NAME fslam_corr
  SOURCES corr_block.cpp corr_lookup.cpp alt_corr_block.cpp corr_reference.cpp corr_dispatch.cpp
          corr_cuda_dispatch.cpp corr_cpu_kernels.cpp corr_benchmark.cpp
  DEPS fslam_torch)

if(FSLAM_HAVE_NVCC)
  add_library(fslam_corr_cuda OBJECT corr_cuda_kernels.cu)
  set_target_properties(fslam_corr_cuda PROPERTIES CUDA_ARCHITECTURES "${FSLAM_CUDA_ARCHITECTURES}"
                                                   POSITION_INDEPENDENT_CODE ON)
  target_compile_options(fslam_corr_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-O3>)
  if(FSLAM_WITH_CUDA)
    target_sources(fslam_corr PRIVATE $<TARGET_OBJECTS:fslam_corr_cuda>)
    target_compile_definitions(fslam_corr PRIVATE FSLAM_CORR_WITH_CUDA=1)
  endif()
endif()

# Core-only benchmark program (no CLI11): `fslam_corr_bench [--device cpu|cuda] [--edges 18,48] ...`.
add_executable(fslam_corr_bench corr_bench_main.cpp)
target_link_libraries(fslam_corr_bench PRIVATE fslam_corr)
fslam_setup_target(fslam_corr_bench)
