cmake_minimum_required(VERSION 3.22)
project(fslam VERSION 0.1.0 LANGUAGES CXX)

# Release unless asked otherwise: the numerics are slow without optimisation.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

set(FSLAM_SANITIZE OFF CACHE STRING
    "Sanitizers in every target: OFF, address (AddressSanitizer + UndefinedBehaviorSanitizer; ON says the same) or thread (ThreadSanitizer)")
set_property(CACHE FSLAM_SANITIZE PROPERTY STRINGS OFF address thread)
option(FSLAM_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; docs/fuzzing.md)" OFF)
option(FSLAM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FSLAM_CORE_ONLY "Build only the core layers (geom, corr, ba, net) and their tests: LibTorch + Eigen" OFF)
option(FSLAM_USE_PCH "Use precompiled headers" ON)
option(FSLAM_UNITY_BUILD "Compile the program's libraries in batches of sources (docs/development.md, Build time)" ON)
set(FSLAM_UNITY_BATCH_SIZE 8 CACHE STRING "Sources per translation unit of a unity build")
option(FSLAM_CUDA "Compile the CUDA kernels when nvcc is found (OFF: CPU paths only, e.g. for sanitizer builds)" ON)
set(FSLAM_CUDA_ARCHITECTURES "80;90" CACHE STRING "CUDA architectures of the kernels")
option(FSLAM_PYTHON_BINDINGS "Build the Python module fslam when FSLAM_PYTHON and its headers are found" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CUDA_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(FslamDependencies)
include(FslamTargets)

# The Python module links the static layer libraries into a shared object, which needs position-independent code
# (-fPIE, Debian's default, rejects e.g. thread_local variables there); every target gets it so the PCH stays shared,
# without symbol interposition so that the code is inlined as under -fPIE.
if(FSLAM_PYTHON_BINDINGS AND NOT FSLAM_CORE_ONLY)
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-fPIC;-fno-semantic-interposition>")
endif()
# A fuzz tree instruments every library for coverage and checks it with ASan + UBSan (UB aborts, so that libFuzzer
# reports it).
if(FSLAM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
add_subdirectory(csrc)
if(FSLAM_FUZZ AND NOT FSLAM_BUILD_TESTS)
  add_subdirectory(tests/fuzz)
endif()
include(FslamInstall)
if(FSLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FSLAM_PYTHON_BINDINGS AND NOT FSLAM_CORE_ONLY)
  add_subdirectory(python)
endif()
