# Training layer tests. One source per line.
fslam_add_test(NAME fslam_train_tests
  SOURCES
    data_parallel_test.cpp
    export_checkpoint_test.cpp
    gradient_scaler_test.cpp
    host_reads_test.cpp
    losses_test.cpp
    one_cycle_test.cpp
    option_tables_test.cpp
    train_benchmark_test.cpp
    training_device_test.cpp
    training_folder_test.cpp
    training_run_test.cpp
    trainer_test.cpp
    training_ba_test.cpp
    whole_step_gradient_test.cpp
    worker_launcher_test.cpp
  DEPS fslam_train_benchmark fslam_geom fslam_data)
# Training on one fixed clip until it is learned (issue 29's overfit check; minutes on 2 cores).
fslam_add_test(NAME fslam_train_overfit_tests
  SOURCES
    overfit_test.cpp
  DEPS fslam_train fslam_data
  LABELS long)
