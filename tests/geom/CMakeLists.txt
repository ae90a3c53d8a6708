fslam_add_test(NAME fslam_geom_tests
  SOURCES so3_test.cpp se3_test.cpp sim3_test.cpp projective_test.cpp
  DEPS fslam_geom)
