add_library(fslam_test_support STATIC test_support.cpp)
target_link_libraries(fslam_test_support PUBLIC fslam_torch GTest::gtest)
fslam_setup_target(fslam_test_support)
target_include_directories(fslam_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Linked into every test binary as an object (a static library would drop it: nothing refers to it).
add_library(fslam_test_fixed_threads OBJECT fixed_threads.cpp)
target_link_libraries(fslam_test_fixed_threads PRIVATE fslam_torch GTest::gtest)
fslam_setup_target(fslam_test_fixed_threads)
# The data and temp-dir rules of every test binary (test_files.h), without LibTorch: the torch-free base and eval
# tests link them too.
add_library(fslam_test_files OBJECT test_files.cpp)
target_link_libraries(fslam_test_files PRIVATE GTest::gtest)
target_compile_options(fslam_test_files PRIVATE ${FSLAM_WARNINGS})
if(FSLAM_SANITIZE)
  target_compile_options(fslam_test_files PRIVATE ${FSLAM_SANITIZER_FLAGS})
endif()
# The main of every test binary (skipped suites exit 77: cmake/FslamTestSuites.cmake). Without LibTorch, so that
# the torch-free fslam_eval_tests uses it too.
add_library(fslam_test_main OBJECT test_main.cpp)
target_link_libraries(fslam_test_main PRIVATE GTest::gtest)
target_compile_options(fslam_test_main PRIVATE ${FSLAM_WARNINGS})
if(FSLAM_SANITIZE)
  target_compile_options(fslam_test_main PRIVATE ${FSLAM_SANITIZER_FLAGS})
endif()
