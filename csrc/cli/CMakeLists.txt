if(FSLAM_WITH_CUDA)
  set(FSLAM_WITH_CUDA_BOOL true)
else()
  set(FSLAM_WITH_CUDA_BOOL false)
endif()
configure_file(version.h.in ${PROJECT_BINARY_DIR}/generated/fslam/version.h @ONLY)

add_executable(fslam
  main.cpp
  config_options.cpp
  stop_on_signal.cpp
  config_command.cpp
  version_command.cpp
  evaluate_traj_command.cpp
  evaluate_command.cpp
  evaluate_map_command.cpp)
target_include_directories(fslam PRIVATE ${PROJECT_BINARY_DIR}/generated ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fslam PRIVATE fslam_model_io fslam_geom CLI11::CLI11 yaml-cpp)  # yaml-cpp: config_command.cpp
target_link_libraries(fslam PRIVATE fslam_eval)
target_sources(fslam PRIVATE bench_command.cpp bench_corr_command.cpp)
target_sources(fslam PRIVATE bench_ba_command.cpp)
target_sources(fslam PRIVATE bench_net_command.cpp prior_features_command.cpp)
target_link_libraries(fslam PRIVATE fslam_net_benchmark fslam_ba_benchmark fslam_corr_benchmark)
target_sources(fslam PRIVATE synth_command.cpp)
target_link_libraries(fslam PRIVATE fslam_data)
target_sources(fslam PRIVATE train_command.cpp bench_train_command.cpp)
target_sources(fslam PRIVATE plot_training_command.cpp)
target_link_libraries(fslam PRIVATE fslam::opencv)
target_sources(fslam PRIVATE export_command.cpp)
target_link_libraries(fslam PRIVATE fslam_train_benchmark)
target_sources(fslam PRIVATE slam_command.cpp bench_slam_command.cpp)
target_link_libraries(fslam PRIVATE fslam_slam fslam_slam_benchmark)
target_sources(fslam PRIVATE view_command.cpp export_map_command.cpp)
target_link_libraries(fslam PRIVATE fslam_results)
fslam_use_spdlog(fslam)
fslam_setup_target(fslam)
fslam_unity_build(fslam)
