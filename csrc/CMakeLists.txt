
# Shared precompiled header (see cmake/FslamTargets.cmake).
add_library(fslam_pch OBJECT pch.cpp)
target_link_libraries(fslam_pch PUBLIC fslam_torch)
if(FSLAM_USE_PCH)
  target_precompile_headers(fslam_pch PRIVATE <ATen/ATen.h> <torch/csrc/autograd/custom_function.h> <vector> <string>)
endif()
fslam_setup_target(fslam_pch)

# The SLAM driver's boundary (scripts/check_layers.py): what a reader hands it, what it reports. Header-only, so that
# the core part of the driver (fslam_slam_core) takes them from the application layers without linking those.
fslam_add_header_library(NAME fslam_frame DIRECTORY data HEADERS frame.h DEPS fslam_torch)
fslam_add_header_library(NAME fslam_run_stats DIRECTORY base HEADERS run_stats.h)

# Layers, bottom-up (DESIGN.md §2). A layer links only layers below it.
# Core: LibTorch (+ Eigen) only.
set(FSLAM_CORE_LAYERS device geom corr ba net)
set(FSLAM_APP_LAYERS base io data eval train slam cli)
foreach(layer ${FSLAM_CORE_LAYERS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
# The SLAM driver's core part (csrc/slam/CMakeLists.txt) also builds without the application layers.
if(FSLAM_CORE_ONLY)
  add_subdirectory(slam)
else()
  foreach(layer ${FSLAM_APP_LAYERS})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
      add_subdirectory(${layer})
    endif()
  endforeach()
endif()
