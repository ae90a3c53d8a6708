fslam_add_library(NAME fslam_geom
  SOURCES so3.cpp se3.cpp sim3.cpp projective.cpp
  DEPS fslam_torch fslam_device)
