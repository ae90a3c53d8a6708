# The bottom of the core (LibTorch only): what every layer shares about the device its tensors live on (which CUDA
# device a call means; counted device→host reads; argument checks on values and uploads that cost no host
# synchronisation).
fslam_add_library(NAME fslam_device SOURCES cuda_device.cpp host_read.cpp upload.cpp value_check.cpp DEPS fslam_torch)
