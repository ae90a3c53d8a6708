// The flow source that `--flow-source network|classical|oracle` and a `fslam slam` config select (slam_config.h),
// shared by the CLI and the Python bindings (docs/python.md) so that both build the same source from the same config.
#pragma once

#include <c10/core/Device.h>

#include <memory>
#include <string>

#include "fslam/io/config.h"
#include "fslam/slam/flow_source.h"

namespace fslam::slam {

// "auto": CUDA device 0 when one is present, else the CPU; otherwise a device name ("cpu", "cuda", "cuda:1").
// Throws fslam::Error for a CUDA device when none is present.
c10::Device inference_device(const std::string& name);

// "oracle": the ground-truth flow (OracleFlowSource with oracle.fallback_depth). "classical": DIS optical flow, no
// weights (ClassicalFlowSource with classical.*). "network": the model at `weights`
// (a training checkpoint or an exported .fslam file, io::load_inference_model) on runtime.device, with
// network.half_features. Throws fslam::Error naming the problem for another kind or a network without weights.
std::shared_ptr<FlowSource> make_flow_source(const std::string& kind, const std::string& weights,
                                             const io::Config& config);

}  // namespace fslam::slam
