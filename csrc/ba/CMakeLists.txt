# BA layer (core: LibTorch + Eigen). The CUDA kernels live in a plain .cu file (no LibTorch headers): linked in
# when the LibTorch found has CUDA, otherwise compiled by nvcc (when present) as a compile check only.
fslam_add_library(NAME fslam_ba
  SOURCES options.cpp residuals.cpp normal_equations.cpp fused_cpu.cpp fused_linearize.cpp fused_cuda.cpp
          bundle_adjustment.cpp reliability.cpp ba_benchmark.cpp
  DEPS fslam_geom fslam_torch Eigen3::Eigen)

if(FSLAM_HAVE_NVCC)
  add_library(fslam_ba_cuda OBJECT ba_cuda_kernels.cu)
  set_target_properties(fslam_ba_cuda PROPERTIES CUDA_ARCHITECTURES "${FSLAM_CUDA_ARCHITECTURES}"
                                                 POSITION_INDEPENDENT_CODE ON)
  target_compile_options(fslam_ba_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-O3>)
  if(FSLAM_WITH_CUDA)
    target_sources(fslam_ba PRIVATE $<TARGET_OBJECTS:fslam_ba_cuda>)
    target_compile_definitions(fslam_ba PRIVATE FSLAM_BA_WITH_CUDA=1)
  endif()
endif()

# Core-only benchmark program (no CLI11): `fslam_ba_bench [--device cpu|cuda] [--keyframes 8,32] ...`.
add_executable(fslam_ba_bench ba_bench_main.cpp)
target_link_libraries(fslam_ba_bench PRIVATE fslam_ba)
fslam_setup_target(fslam_ba_bench)
