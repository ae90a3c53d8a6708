# fslam_eval: trajectory and map metrics. Eigen + OpenCV only, no LibTorch: it is set up without the shared
# precompiled header (fslam_setup_target would reuse the LibTorch PCH and its flags).
add_library(fslam_eval STATIC
  trajectory.cpp
  trajectory_io.cpp
  association.cpp
  umeyama.cpp
  statistics.cpp
  trajectory_metrics.cpp
  trajectory_plot.cpp
  nice_ticks.cpp
  kd_tree.cpp
  map_metrics.cpp
  auc.cpp
  dataset_evaluation.cpp
  depth_fusion.cpp
  run_stats.cpp
  point_cloud_io.cpp)
target_link_libraries(fslam_eval PUBLIC Eigen3::Eigen PRIVATE fslam::opencv fslam_atomic_file)
target_include_directories(fslam_eval PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_compile_options(fslam_eval PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${FSLAM_WARNINGS}>)
if(FSLAM_SANITIZE)
  target_compile_options(fslam_eval PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${FSLAM_SANITIZER_FLAGS}>)
  target_link_options(fslam_eval PUBLIC ${FSLAM_SANITIZER_FLAGS})
endif()

# fslam_results: a finished SLAM run read back from its directory and what is made of it (the map exports, the
# viewer page). A library of its own because the depth maps are read through io/npy.h, i.e. with LibTorch, which
# fslam_eval does without.
fslam_add_library(NAME fslam_results
  SOURCES
    coloured_cloud.cpp
    json_value.cpp
    map_export.cpp
    slam_results.cpp
    viewer_page.cpp
  DEPS fslam_eval fslam_io
  PRIVATE_DEPS fslam::opencv)
