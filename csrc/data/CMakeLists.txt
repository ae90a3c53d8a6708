fslam_add_library(NAME fslam_data
  SOURCES sequence.cpp image_utils.cpp readers.cpp live_stream.cpp synth.cpp synth_layouts.cpp tartanair_dataset.cpp
          clip_loader.cpp
  DEPS fslam_base fslam_io fslam_geom fslam_frame fslam_torch fslam::opencv Eigen3::Eigen)
