# fslam_eval: trajectory and map metrics. Eigen + OpenCV only, no LibTorch.
fslam_add_library(NAME fslam_eval WITHOUT_TORCH
  SOURCES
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
  DEPS fslam_base Eigen3::Eigen
  PRIVATE_DEPS fslam::opencv)

# fslam_results: a finished SLAM run read back from its directory and what is made of it (the map exports, the
# viewer page). A library of its own because the depth maps are read through io/npy.h, i.e. with LibTorch, which
# fslam_eval does without.
fslam_add_library(NAME fslam_results
  SOURCES
    map_export.cpp
    slam_results.cpp
    viewer_page.cpp
  DEPS fslam_eval fslam_io
  PRIVATE_DEPS fslam::opencv)
