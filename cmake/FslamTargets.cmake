# Helpers that give every fslam target the same flags, so that the precompiled header can be shared.

set(FSLAM_WARNINGS -Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
# FSLAM_SANITIZE: ASan and TSan cannot share a process, so one tree has one or the other (scripts/sanitize.sh).
string(TOLOWER "${FSLAM_SANITIZE}" FSLAM_SANITIZE_KIND)
if(FSLAM_SANITIZE_KIND STREQUAL "thread")
  set(FSLAM_SANITIZER_FLAGS -fsanitize=thread -fno-omit-frame-pointer)
elseif(FSLAM_SANITIZE_KIND MATCHES "^(on|address|1|true|yes)$")
  set(FSLAM_SANITIZER_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer)
elseif(FSLAM_SANITIZE_KIND MATCHES "^(off|0|false|no|)$")
  set(FSLAM_SANITIZER_FLAGS "")
else()
  message(FATAL_ERROR "FSLAM_SANITIZE must be OFF, address (or ON) or thread, got '${FSLAM_SANITIZE}'")
endif()

# One precompiled header for every target that includes LibTorch: ATen and the autograd Function API.
# It is built once (target fslam_pch) and reused by all others (REUSE_FROM needs identical flags).
# fslam_setup_target(target [WITHOUT_TORCH]): WITHOUT_TORCH for a target that includes no LibTorch header (base,
# eval and their tests): no precompiled header, whose reuse would give it LibTorch's flags.
function(fslam_setup_target target)
  target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${FSLAM_WARNINGS}>)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
  if(FSLAM_SANITIZER_FLAGS)
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${FSLAM_SANITIZER_FLAGS}>)
    target_link_options(${target} PUBLIC ${FSLAM_SANITIZER_FLAGS})
  endif()
  if(FSLAM_USE_PCH AND NOT target STREQUAL fslam_pch AND NOT "WITHOUT_TORCH" IN_LIST ARGN)
    target_precompile_headers(${target} REUSE_FROM fslam_pch)
  endif()
endfunction()

# fslam_unity_build(target): with FSLAM_UNITY_BUILD, the target's C++ sources compile FSLAM_UNITY_BATCH_SIZE to a
# translation unit. Each unit that includes LibTorch pays the precompiled header's load (a 470 MB image) and the
# parse of the headers it adds; a batch pays them once. The program's libraries and its CLI use it; the tests do
# not (their files repeat helper names in anonymous namespaces, and a test edit should rebuild one file).
function(fslam_unity_build target)
  if(FSLAM_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${FSLAM_UNITY_BATCH_SIZE})
    # GCC takes every source a unity file includes for a header, and warns where a type of an anonymous namespace
    # is a member of another type, which in a source file is fine.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wno-subobject-linkage>)
    endif()
  endif()
endfunction()

# fslam_add_library(NAME name SOURCES ... [HEADERS ...] DEPS ... [PRIVATE_DEPS ...] [WITHOUT_TORCH]): a layer
# library. HEADERS names the headers of include/fslam/<layer>/ without a source of their own that belong to it
# (scripts/check_layers.py reads them; any other header belongs to the library with its .cpp, else to fslam_<layer>).
function(fslam_add_library)
  cmake_parse_arguments(ARG "WITHOUT_TORCH" "NAME" "SOURCES;HEADERS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  fslam_unity_build(${ARG_NAME})
  if(ARG_WITHOUT_TORCH)
    fslam_setup_target(${ARG_NAME} WITHOUT_TORCH)
  else()
    fslam_setup_target(${ARG_NAME})
  endif()
endfunction()

# fslam_add_header_library(NAME name DIRECTORY layer HEADERS ... [DEPS ...]): header-only value types of
# include/fslam/<layer>/ that layers share without linking each other (an INTERFACE library).
function(fslam_add_header_library)
  cmake_parse_arguments(ARG "" "NAME;DIRECTORY" "HEADERS;DEPS" ${ARGN})
  add_library(${ARG_NAME} INTERFACE)
  target_include_directories(${ARG_NAME} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
  target_link_libraries(${ARG_NAME} INTERFACE ${ARG_DEPS})
endfunction()

# fslam_add_test(NAME name SOURCES ... DEPS ... [LABELS ...]): one gtest binary per layer, a CTest entry per suite.
function(fslam_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES} $<TARGET_OBJECTS:fslam_test_fixed_threads> $<TARGET_OBJECTS:fslam_test_main>)
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} fslam_test_support GTest::gtest)
  fslam_setup_target(${ARG_NAME})
  set(labels ${ARG_LABELS})
  if(NOT labels)
    set(labels unit)
  endif()
  fslam_add_test_suites(TARGET ${ARG_NAME} LABELS ${labels} ENVIRONMENT "FSLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# fslam_add_cuda_kernels(LIBRARY lib DEFINE NAME SOURCES a.cu ...): a layer's CUDA kernels (plain .cu files, no
# LibTorch headers) as an object library, linked into LIBRARY (which then sees NAME=1) when the LibTorch found has
# CUDA; otherwise compiled by nvcc, when present, as a compile check only.
function(fslam_add_cuda_kernels)
  cmake_parse_arguments(ARG "" "LIBRARY;DEFINE" "SOURCES" ${ARGN})
  if(NOT FSLAM_HAVE_NVCC)
    return()
  endif()
  set(objects ${ARG_LIBRARY}_cuda)
  add_library(${objects} OBJECT ${ARG_SOURCES})
  set_target_properties(${objects} PROPERTIES CUDA_ARCHITECTURES "${FSLAM_CUDA_ARCHITECTURES}"
                                              POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${objects} PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-O3>)
  if(FSLAM_WITH_CUDA)
    target_sources(${ARG_LIBRARY} PRIVATE $<TARGET_OBJECTS:${objects}>)
    target_compile_definitions(${ARG_LIBRARY} PRIVATE ${ARG_DEFINE}=1)
  endif()
endfunction()
