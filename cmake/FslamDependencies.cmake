# Finds LibTorch (PyPI wheel or Debian), Eigen, and -- unless FSLAM_CORE_ONLY -- the application libraries.

# Torch's CUDA setup ignores CMAKE_CUDA_ARCHITECTURES and compiles for TORCH_CUDA_ARCH_LIST (a dozen targets by
# default); restrict it to ours.
if(NOT DEFINED TORCH_CUDA_ARCH_LIST AND NOT DEFINED ENV{TORCH_CUDA_ARCH_LIST})
  set(TORCH_CUDA_ARCH_LIST "8.0;9.0")
endif()
find_package(Torch REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# The wheel's TorchConfig adds its flags (ABI macro) to TORCH_CXX_FLAGS; keep them for every target.
string(REPLACE " " ";" FSLAM_TORCH_CXX_FLAGS "${TORCH_CXX_FLAGS}")

# The wheel's CUDA libraries (nvidia/*/lib beside torch/) must win over the CUDA toolkit's older copies (e.g. NCCL)
# both when linking and at run time.
get_filename_component(FSLAM_TORCH_SITE "${TORCH_INSTALL_PREFIX}/.." ABSOLUTE)
file(GLOB FSLAM_WHEEL_CUDA_LIBDIRS LIST_DIRECTORIES true "${FSLAM_TORCH_SITE}/nvidia/*/lib")
set(FSLAM_TORCH_LINK_OPTIONS)
foreach(dir ${FSLAM_WHEEL_CUDA_LIBDIRS})
  list(APPEND FSLAM_TORCH_LINK_OPTIONS "LINKER:-rpath-link,${dir}" "LINKER:-rpath,${dir}")
endforeach()

# CUDA: linked in when this LibTorch has CUDA; the .cu files are compiled whenever nvcc exists (compile check).
set(FSLAM_TORCH_HAS_CUDA OFF)
if(TARGET torch_cuda OR TORCH_CUDA_LIBRARIES OR CUDA_FOUND)
  set(FSLAM_TORCH_HAS_CUDA ON)
endif()
include(CheckLanguage)
set(FSLAM_HAVE_NVCC OFF)
if(FSLAM_CUDA)
  check_language(CUDA)
endif()
if(FSLAM_CUDA AND CMAKE_CUDA_COMPILER)
  set(CMAKE_CUDA_STANDARD 17)
  set(CMAKE_CUDA_STANDARD_REQUIRED ON)
  set(CMAKE_CUDA_ARCHITECTURES ${FSLAM_CUDA_ARCHITECTURES})
  enable_language(CUDA)
  set(FSLAM_HAVE_NVCC ON)
endif()
set(FSLAM_WITH_CUDA OFF)
if(FSLAM_TORCH_HAS_CUDA AND FSLAM_HAVE_NVCC)
  set(FSLAM_WITH_CUDA ON)
endif()
message(STATUS "fslam: LibTorch ${Torch_VERSION}, LibTorch CUDA ${FSLAM_TORCH_HAS_CUDA}, nvcc ${FSLAM_HAVE_NVCC}, "
               "CUDA kernels linked ${FSLAM_WITH_CUDA}")

# The Python packages the tools and tests use (scripts/setup.sh pins them), recorded for `fslam version`.
set(FSLAM_NUMPY_VERSION "not found")
set(FSLAM_EVO_VERSION "not found")
if(FSLAM_PYTHON)
  execute_process(COMMAND ${FSLAM_PYTHON} -c "import numpy; print(numpy.__version__)"
                  OUTPUT_VARIABLE _numpy OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _numpy_status ERROR_QUIET)
  execute_process(COMMAND ${FSLAM_PYTHON} -c "import evo; print(evo.__version__.lstrip('v'))"
                  OUTPUT_VARIABLE _evo OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _evo_status ERROR_QUIET)
  if(_numpy_status EQUAL 0)
    set(FSLAM_NUMPY_VERSION ${_numpy})
  endif()
  if(_evo_status EQUAL 0)
    set(FSLAM_EVO_VERSION ${_evo})
  endif()
endif()

if(NOT FSLAM_CORE_ONLY)
  # Debian ships OpenCVConfig.cmake only in the large libopencv-dev meta-package; without it, find the component
  # libraries directly (cmake/FslamOpenCV.cmake).
  include(FslamOpenCV)
  find_package(yaml-cpp REQUIRED)
  find_package(spdlog REQUIRED)
  find_package(CLI11 REQUIRED)
endif()
if(FSLAM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(FslamTestSuites)
endif()

# spdlog (Debian) is built against Debian's fmt 9, but LibTorch's include directory carries fmt 12 headers that
# would shadow it. Targets that log call fslam_use_spdlog(), which puts a directory holding only a link to Debian's
# fmt headers first on their include path.
if(NOT FSLAM_CORE_ONLY)
  find_package(fmt REQUIRED)
  get_target_property(FSLAM_FMT_INCLUDE fmt::fmt INTERFACE_INCLUDE_DIRECTORIES)
  set(FSLAM_SYSTEM_FMT_DIR ${PROJECT_BINARY_DIR}/system_fmt)
  file(MAKE_DIRECTORY ${FSLAM_SYSTEM_FMT_DIR})
  file(CREATE_LINK ${FSLAM_FMT_INCLUDE}/fmt ${FSLAM_SYSTEM_FMT_DIR}/fmt SYMBOLIC)
endif()
function(fslam_use_spdlog target)
  target_include_directories(${target} BEFORE PRIVATE ${FSLAM_SYSTEM_FMT_DIR})
  target_link_libraries(${target} PRIVATE spdlog::spdlog)
endfunction()

# LibTorch as one target: libraries, the wheel's compile flags and the CUDA library paths above.
# OpenMP: LibTorch's at::parallel_for is an inline template that runs serially unless the code that calls it is
# compiled with OpenMP (_OPENMP), so our CPU kernels need -fopenmp; at run time they share the libgomp.so.1 that
# LibTorch loads (same soname).
find_package(OpenMP REQUIRED COMPONENTS CXX)
add_library(fslam_torch INTERFACE)
target_link_libraries(fslam_torch INTERFACE ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)
target_compile_options(fslam_torch INTERFACE ${FSLAM_TORCH_CXX_FLAGS})
target_link_options(fslam_torch INTERFACE ${FSLAM_TORCH_LINK_OPTIONS})
