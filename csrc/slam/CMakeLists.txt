# Online SLAM layer (core + io + data + eval). One source per line.
fslam_add_library(NAME fslam_slam
  SOURCES
    factor_graph.cpp
    frame_distance.cpp
    graph_update.cpp
    keyframe_buffer.cpp
    network_flow_source.cpp
    next_keyframe.cpp
    oracle_flow_source.cpp
    point_cloud.cpp
    proximity_edges.cpp
    run_stats.cpp
    slam_config.cpp
    slam_options.cpp
    slam_outputs.cpp
    slam_run.cpp
    slam_system.cpp
    trajectory_filler.cpp
  DEPS fslam_torch fslam_geom fslam_corr fslam_ba fslam_net fslam_io fslam_data fslam_eval)
if(FSLAM_WITH_CUDA)
  target_compile_definitions(fslam_slam PRIVATE FSLAM_SLAM_WITH_CUDA=1)
endif()
