# fslam_add_test_suites(TARGET t [LABELS ...] [ENVIRONMENT ...]): registers a gtest binary with CTest, one entry per
# test suite (not per test, as gtest_discover_tests does). Why: every test process pays LibTorch's start-up (1.1 s
# of operator registration here; 3.5 s under ASan) while most tests run in milliseconds, so per-test processes spent
# more time starting than testing. A suite shares one process, as gtest intends; a failure names the test in the
# output. The list is made after every link (as gtest_discover_tests' POST_BUILD mode); a binary that was not built
# (a partial build, scripts/sanitize.sh) registers a failing `<t>_NOT_BUILT` entry.
set(FSLAM_LIST_TEST_SUITES_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/FslamListTestSuites.cmake)
set(FSLAM_TEST_SKIP_CODE 77)  # tests/support/test_main.cpp: every test of the suite skipped

function(fslam_add_test_suites)
  cmake_parse_arguments(ARG "" "TARGET" "LABELS;ENVIRONMENT" ${ARGN})
  set(ctest_file ${CMAKE_CURRENT_BINARY_DIR}/${ARG_TARGET}_suites.cmake)
  string(REPLACE ";" "|" labels "${ARG_LABELS}")
  string(REPLACE ";" "|" environment "${ARG_ENVIRONMENT}")
  add_custom_command(TARGET ${ARG_TARGET} POST_BUILD
    BYPRODUCTS ${ctest_file}
    COMMAND ${CMAKE_COMMAND} -D EXECUTABLE=$<TARGET_FILE:${ARG_TARGET}> -D OUTPUT=${ctest_file}
            -D WORKING_DIRECTORY=${PROJECT_SOURCE_DIR} -D LABELS=${labels} -D ENVIRONMENT=${environment}
            -D SKIP_CODE=${FSLAM_TEST_SKIP_CODE} -P ${FSLAM_LIST_TEST_SUITES_SCRIPT}
    VERBATIM)
  set(include_file ${CMAKE_CURRENT_BINARY_DIR}/${ARG_TARGET}_include.cmake)
  file(WRITE ${include_file}
    "if(EXISTS [==[${ctest_file}]==])\n"
    "  include([==[${ctest_file}]==])\n"
    "else()\n"
    "  add_test([==[${ARG_TARGET}_NOT_BUILT]==] [==[${ARG_TARGET}_NOT_BUILT]==])\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${include_file})
endfunction()
