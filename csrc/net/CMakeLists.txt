# Network layer (core: LibTorch only). One source per line so that additions are one-line edits.
fslam_add_library(NAME fslam_net
  SOURCES
    autocast.cpp
    conv_gru.cpp
    convex_upsample.cpp
    descriptor_fusion.cpp
    feature_pca.cpp
    gradient_gate.cpp
    hybrid_flow_net.cpp
    options_table.cpp
    residual_encoder.cpp
    update_operator.cpp
    prior/context_net.cpp
    prior/dinov2.cpp
    prior/edgenext.cpp
    prior/feature_net.cpp
    prior/layers.cpp
    prior/prior_branch.cpp
    prior/prior_weights.cpp
  DEPS fslam_torch fslam_geom fslam_corr fslam_ba)

# What the benchmarks measure with (time, memory, stages) and the network benchmark (`fslam bench net`): their own
# library, outside the production one. The slam and train benchmarks build on it.
fslam_add_library(NAME fslam_net_benchmark
  SOURCES
    benchmark_support.cpp
    convolution_flops.cpp
    net_benchmark.cpp
    stage_profiler.cpp
  DEPS fslam_net)
# The memory measure reads the CUDA caching allocator's statistics when LibTorch has CUDA.
if(FSLAM_TORCH_HAS_CUDA)
  target_compile_definitions(fslam_net_benchmark PRIVATE FSLAM_NET_WITH_CUDA=1)
endif()

# Core-only benchmark program (no CLI11): `fslam_net_bench [--device cpu|cuda] [--dtypes float32,float16] ...`.
add_executable(fslam_net_bench net_bench_main.cpp)
target_link_libraries(fslam_net_bench PRIVATE fslam_net_benchmark)
fslam_setup_target(fslam_net_bench)
