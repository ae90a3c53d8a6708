add_library(fslam_test_support STATIC test_support.cpp)
target_link_libraries(fslam_test_support PUBLIC fslam_torch GTest::gtest)
fslam_setup_target(fslam_test_support)
target_include_directories(fslam_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Linked into every test binary as an object (a static library would drop it: nothing refers to it).
add_library(fslam_test_fixed_threads OBJECT fixed_threads.cpp)
target_link_libraries(fslam_test_fixed_threads PRIVATE fslam_torch GTest::gtest)
fslam_setup_target(fslam_test_fixed_threads)
# The main of every test binary (skipped suites exit 77: cmake/FslamTestSuites.cmake) and its file rules
# (test_files.h: the shared data, temp dirs). Without LibTorch, so that the torch-free base and eval tests use them
# too.
add_library(fslam_test_main OBJECT test_main.cpp test_files.cpp)
target_link_libraries(fslam_test_main PRIVATE GTest::gtest)
target_compile_options(fslam_test_main PRIVATE ${FSLAM_WARNINGS})
if(FSLAM_SANITIZER_FLAGS)
  target_compile_options(fslam_test_main PRIVATE ${FSLAM_SANITIZER_FLAGS})
endif()
