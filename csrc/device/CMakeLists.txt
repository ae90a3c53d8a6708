# The bottom of the core (LibTorch only): what every layer that calls CUDA shares about the device it runs on.
fslam_add_library(NAME fslam_device SOURCES cuda_device.cpp DEPS fslam_torch)
