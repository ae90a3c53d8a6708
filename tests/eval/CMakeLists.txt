# fslam_eval_tests: without LibTorch (and so without fslam_test_support and the shared PCH), like fslam_eval.
add_executable(fslam_eval_tests
  $<TARGET_OBJECTS:fslam_test_main>
  association_test.cpp
  umeyama_test.cpp
  trajectory_metrics_test.cpp
  trajectory_plot_test.cpp
  nice_ticks_test.cpp
  map_metrics_test.cpp
  dataset_evaluation_test.cpp
  depth_fusion_test.cpp
  evo_crosscheck_test.cpp)
target_link_libraries(fslam_eval_tests PRIVATE fslam_eval fslam::opencv GTest::gtest)
target_include_directories(fslam_eval_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/base ${PROJECT_SOURCE_DIR}/tests/support)
fslam_setup_target(fslam_eval_tests WITHOUT_TORCH)
set(fslam_eval_test_env "FSLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
if(FSLAM_PYTHON)
  list(APPEND fslam_eval_test_env "FSLAM_PYTHON=${FSLAM_PYTHON}")
endif()
fslam_add_test_suites(TARGET fslam_eval_tests LABELS unit ENVIRONMENT "${fslam_eval_test_env}")

# End-to-end checks of the two subcommands, when the fslam program is part of this build.
if(TARGET fslam)
  foreach(case traj_sim3 traj_se3_tum_rule traj_euroc_kitti traj_json_plot_rpe traj_errors dataset_tum
               benchmark_protocols dataset_keyframes_map map)
    add_test(NAME eval_cli.${case}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/evaluate_cli_test.sh $<TARGET_FILE:fslam>
                     ${PROJECT_SOURCE_DIR}/../shared/data ${case})
    set_tests_properties(eval_cli.${case} PROPERTIES LABELS unit)
  endforeach()
endif()

# fslam_results_tests: the results reader, the map exports and the viewer page (LibTorch through io/npy.h).
fslam_add_test(NAME fslam_results_tests
  SOURCES map_export_test.cpp viewer_page_test.cpp
  DEPS fslam_results fslam::opencv)
target_include_directories(fslam_results_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/base)
