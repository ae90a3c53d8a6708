# Two small programs that use fslam as an installed package:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<fslam install prefix> && cmake --build build-examples
# The suite builds and runs them against an install outside the source tree (tests/package/).
cmake_minimum_required(VERSION 3.22)
project(fslam_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(fslam 0.1 CONFIG REQUIRED)

add_executable(evaluate_pair evaluate_pair/main.cpp)
target_link_libraries(evaluate_pair PRIVATE fslam::eval)

add_executable(slam_sequence slam_sequence/main.cpp)
target_link_libraries(slam_sequence PRIVATE fslam::slam)
