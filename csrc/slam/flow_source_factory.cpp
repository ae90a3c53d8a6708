#include "fslam/slam/flow_source_factory.h"

#include <torch/cuda.h>

#include "fslam/io/model_file.h"
#include "fslam/slam/classical_flow_source.h"
#include "fslam/slam/network_flow_source.h"
#include "fslam/slam/oracle_flow_source.h"
#include "fslam/slam/slam_config.h"
#include "fslam/util/check.h"

namespace fslam::slam {

c10::Device inference_device(const std::string& name) {
  if (name == "auto") return torch::cuda::is_available() ? c10::Device(c10::kCUDA, 0) : c10::Device(c10::kCPU);
  const c10::Device device(name);
  FSLAM_CHECK(!device.is_cuda() || torch::cuda::is_available(), "runtime.device is ", name,
              " but no CUDA device is present");
  return device;
}

std::shared_ptr<FlowSource> make_flow_source(const std::string& kind, const std::string& weights,
                                             const io::Config& config) {
  const SlamConfig settings = slam_config_from(config);
  if (kind == "oracle") return std::make_shared<OracleFlowSource>(settings.oracle);
  if (kind == "classical") return std::make_shared<ClassicalFlowSource>(settings.classical);
  FSLAM_CHECK(kind == "network", "the flow source must be network, classical or oracle, got '", kind, "'");
  FSLAM_CHECK(!weights.empty(), "the network flow source needs weights (a training checkpoint or a .fslam file)");
  const c10::Device device = inference_device(config.get_string("runtime.device"));
  const io::LoadedModel loaded = io::load_inference_model(weights, device);
  return std::make_shared<NetworkFlowSource>(loaded.model, settings.half_features);
}

}  // namespace fslam::slam
