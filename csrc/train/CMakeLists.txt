# Training layer. One source per line.
fslam_add_library(NAME fslam_train
  SOURCES
    losses.cpp
    one_cycle.cpp
    trainer.cpp
    training_run.cpp
  DEPS fslam_torch fslam_geom fslam_net fslam_io fslam_data)
