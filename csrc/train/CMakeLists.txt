# Training layer. One source per line.
fslam_add_library(NAME fslam_train
  SOURCES
    distributed.cpp
    gradient_scaler.cpp
    losses.cpp
    one_cycle.cpp
    trainer.cpp
    training_folder.cpp
    training_run.cpp
    validation.cpp
    worker_launcher.cpp
  DEPS fslam_torch fslam_geom fslam_net fslam_model_io fslam_data)

# The training-step benchmark (`fslam bench train`): its own library, outside the production one.
fslam_add_library(NAME fslam_train_benchmark SOURCES train_benchmark.cpp DEPS fslam_train fslam_net_benchmark)

# c10d backends: the wheel's libtorch_cpu has Gloo compiled in but ships no Gloo headers (Debian's libgloo-dev
# provides them); NCCL comes with a CUDA LibTorch (header from the wheel's nvidia/nccl or the CUDA toolkit). The
# wheel's flags define USE_C10D_GLOO/NCCL for every target; FSLAM_WITH_GLOO/NCCL say whether the headers exist.
find_path(FSLAM_GLOO_INCLUDE_DIR gloo/rendezvous/store.h)
if(FSLAM_GLOO_INCLUDE_DIR)
  set_property(SOURCE distributed.cpp APPEND PROPERTY COMPILE_DEFINITIONS FSLAM_WITH_GLOO USE_C10D_GLOO)
  if(NOT FSLAM_GLOO_INCLUDE_DIR STREQUAL "/usr/include")  # never -I the system directory (breaks #include_next)
    set_property(SOURCE distributed.cpp APPEND PROPERTY INCLUDE_DIRECTORIES ${FSLAM_GLOO_INCLUDE_DIR})
  endif()
endif()
if(FSLAM_TORCH_HAS_CUDA)
  find_path(FSLAM_NCCL_INCLUDE_DIR nccl.h HINTS ${FSLAM_TORCH_SITE}/nvidia/nccl/include)
endif()
if(FSLAM_TORCH_HAS_CUDA AND FSLAM_NCCL_INCLUDE_DIR)
  set_property(SOURCE distributed.cpp APPEND PROPERTY COMPILE_DEFINITIONS FSLAM_WITH_NCCL USE_C10D_NCCL)
  set_property(SOURCE distributed.cpp APPEND PROPERTY INCLUDE_DIRECTORIES ${FSLAM_NCCL_INCLUDE_DIR})
endif()
message(STATUS "fslam: data-parallel backends: Gloo ${FSLAM_GLOO_INCLUDE_DIR}, NCCL ${FSLAM_NCCL_INCLUDE_DIR}")
