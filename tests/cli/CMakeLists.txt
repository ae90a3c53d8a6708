# End-to-end checks of the fslam program (exit codes and messages), one CTest entry per case.
foreach(case help unknown_subcommand view_and_export_map version config_unknown_key config_malformed config_missing_file config_resolved config_of_every_command train_bad_config train_nproc train_worker_killed train_sigkill_resume export_errors
             slam_live_and_signal write_fails_when_the_disk_is_full bad_log_level bench_slam bench_slam_bad_options
             output_not_writable missing_inputs_named nan_intrinsics disk_full_keeps_previous_outputs
             reruns_clear_abandoned_temporaries train_kill_inside_checkpoint_write export_disk_full_keeps_previous_model
             shipped_model_tracks)
  add_test(NAME cli.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:fslam> ${case})
  set_tests_properties(cli.${case} PROPERTIES LABELS unit)
endforeach()

# `fslam prior-features` end to end (parity with the reference through the program, other sizes, errors).
fslam_add_test(NAME fslam_cli_prior_features_tests
  SOURCES prior_features_test.cpp
  DEPS fslam_prior_test_support fslam_model_io fslam::opencv)
target_compile_definitions(fslam_cli_prior_features_tests PRIVATE FSLAM_BINARY="$<TARGET_FILE:fslam>")
add_dependencies(fslam_cli_prior_features_tests fslam)
