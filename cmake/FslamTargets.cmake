# Helpers that give every fslam target the same flags, so that the precompiled header can be shared.

set(FSLAM_WARNINGS -Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
set(FSLAM_SANITIZER_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer)

# One precompiled header for every target that includes LibTorch: ATen and the autograd Function API.
# It is built once (target fslam_pch) and reused by all others (REUSE_FROM needs identical flags).
function(fslam_setup_target target)
  target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${FSLAM_WARNINGS}>)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
  if(FSLAM_SANITIZE)
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${FSLAM_SANITIZER_FLAGS}>)
    target_link_options(${target} PUBLIC ${FSLAM_SANITIZER_FLAGS})
  endif()
  if(FSLAM_USE_PCH AND NOT target STREQUAL fslam_pch)
    target_precompile_headers(${target} REUSE_FROM fslam_pch)
  endif()
endfunction()

# fslam_add_library(NAME name SOURCES ... DEPS ...): a layer library.
function(fslam_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  fslam_setup_target(${ARG_NAME})
endfunction()

# fslam_add_test(NAME name SOURCES ... DEPS ... [LABELS ...]): one gtest binary per layer, tests discovered.
function(fslam_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} fslam_test_support GTest::gtest GTest::gtest_main)
  fslam_setup_target(${ARG_NAME})
  set(labels ${ARG_LABELS})
  if(NOT labels)
    set(labels unit)
  endif()
  gtest_discover_tests(${ARG_NAME}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES LABELS "${labels}" ENVIRONMENT "FSLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()
