# Online SLAM layer. One source per line.
# The driver (fslam_slam_core) needs only LibTorch, the core layers and the header-only boundary types (fslam_frame,
# fslam_run_stats: csrc/CMakeLists.txt), so it builds with FSLAM_CORE_ONLY (e.g. on a GPU machine with nothing but
# CUDA LibTorch) together with its benchmark.
fslam_add_library(NAME fslam_slam_core
  SOURCES
    factor_graph.cpp
    frame_distance.cpp
    graph_update.cpp
    host_sync.cpp
    keyframe_buffer.cpp
    network_flow_source.cpp
    next_keyframe.cpp
    oracle_flow_source.cpp
    point_cloud.cpp
    proximity_edges.cpp
    robust_reweighting.cpp
    peak_memory.cpp
    slam_options.cpp
    slam_system.cpp
    trajectory_filler.cpp
  HEADERS flow_source.h
  DEPS fslam_torch fslam_geom fslam_corr fslam_ba fslam_net fslam_frame fslam_run_stats)
if(FSLAM_WITH_CUDA)
  target_compile_definitions(fslam_slam_core PRIVATE FSLAM_SLAM_WITH_CUDA=1)
endif()

# The driver's benchmark (`fslam bench slam`, fslam_slam_bench): its own library, outside the production one.
fslam_add_library(NAME fslam_slam_benchmark SOURCES slam_benchmark.cpp DEPS fslam_slam_core fslam_net_benchmark)
if(FSLAM_WITH_CUDA)
  target_compile_definitions(fslam_slam_benchmark PRIVATE FSLAM_SLAM_WITH_CUDA=1)
endif()

# Core-only benchmark program (no CLI11): `fslam_slam_bench [--device cpu|cuda] [--frames N] ...`.
add_executable(fslam_slam_bench slam_bench_main.cpp)
target_link_libraries(fslam_slam_bench PRIVATE fslam_slam_benchmark)
fslam_setup_target(fslam_slam_bench)

# The application part: configs, output files, the run loop of `fslam slam` (io, data, eval) and the classical flow
# source (OpenCV's DIS optical flow).
if(NOT FSLAM_CORE_ONLY)
  fslam_add_library(NAME fslam_slam
    SOURCES
      classical_flow_source.cpp
      classical_pair_flow.cpp
      flow_source_factory.cpp
      pair_flow_cache.cpp
      slam_config.cpp
      slam_outputs.cpp
      slam_run.cpp
      slam_session.cpp
    DEPS fslam_slam_core fslam_model_io fslam_data fslam_eval
    PRIVATE_DEPS fslam::opencv)
endif()
