// fslam.PriorBranch (the frozen FoundationStereo prior, fslam/net/prior/prior_branch.h) and fslam.HybridFlowNet
// (a model file loaded by io::load_inference_model): forward passes for inference, without autograd.
#include <ATen/core/grad_mode.h>

#include <memory>
#include <optional>
#include <string>

#include "bindings.h"
#include "fslam/io/model_file.h"
#include "fslam/net/hybrid_flow_net.h"
#include "fslam/net/prior/prior_branch.h"
#include "fslam/net/prior/prior_weights.h"
#include "fslam/slam/flow_source_factory.h"
#include "fslam/util/check.h"

namespace fslam::python {
namespace {

// [B, 3, H, W] (a tensor; [3, H, W] gets B = 1) or an H×W×3 numpy image, uint8 or float in 0..255.
at::Tensor batch_image_argument(const py::handle& object) {
  const bool tensor = THPVariable_Check(object.ptr());
  at::Tensor image = as_tensor(object, "image");
  if (!tensor && image.dim() == 3 && image.size(2) == 3) image = image.permute({2, 0, 1});
  if (image.dim() == 3) image = image.unsqueeze(0);
  FSLAM_CHECK(image.dim() == 4 && image.size(1) == 3, "image must be [B, 3, H, W] (or [3, H, W], H x W x 3), got ",
              image.sizes());
  return image;
}

class PriorBranch {
 public:
  PriorBranch(const std::optional<py::object>& weights, bool attention, const std::string& device) {
    net::prior::PriorBranchOptions options;
    options.attention = attention;
    branch_ = std::make_shared<net::prior::PriorBranch>(options);
    if (weights && !weights->is_none()) {
      net::prior::load_prior_weights(*branch_, path_string(*weights));
    }
    branch_->to(slam::inference_device(device));
  }

  py::dict forward(const py::object& image) const {
    const at::Tensor input = batch_image_argument(image).to(device());
    net::prior::PriorOutput out;
    {
      py::gil_scoped_release release;
      const at::NoGradGuard no_grad;
      out = branch_->forward(input);
    }
    py::dict d;
    d["features"] = out.features;
    d["hidden"] = out.hidden;
    d["context"] = out.context;
    if (out.spatial_attention.defined()) d["spatial_attention"] = out.spatial_attention;
    return d;
  }

  py::dict state_dict() const {
    py::dict d;
    for (const auto& p : branch_->named_parameters()) d[py::str(p.key())] = p.value();
    for (const auto& b : branch_->named_buffers()) d[py::str(b.key())] = b.value();
    return d;
  }

  c10::Device device() const { return branch_->parameters().front().device(); }

 private:
  std::shared_ptr<net::prior::PriorBranch> branch_;
};

class HybridFlowNet {
 public:
  explicit HybridFlowNet(io::LoadedModel loaded) : loaded_(std::move(loaded)) {}

  static HybridFlowNet load(const py::object& path, const std::string& device) {
    return HybridFlowNet(io::load_inference_model(path_string(path), slam::inference_device(device)));
  }

  // images [B, N, 3, H, W] uint8 (or float 0..255); [N, 3, H, W] gets B = 1.
  py::dict encode(const py::object& images) {
    at::Tensor input = as_tensor(images, "images");
    if (input.dim() == 4) input = input.unsqueeze(0);
    FSLAM_CHECK(input.dim() == 5 && input.size(2) == 3, "images must be [B, N, 3, H, W] or [N, 3, H, W], got ",
                input.sizes());
    input = input.to(device());
    net::FrameFeatures features;
    {
      py::gil_scoped_release release;
      const at::NoGradGuard no_grad;
      features = loaded_.model->encode(input);
    }
    py::dict d;
    d["descriptor"] = features.descriptor;
    d["hidden"] = features.hidden;
    d["input"] = features.input;
    return d;
  }

  std::string prior() const { return net::prior_kind_name(loaded_.options.prior); }
  int64_t parameter_count() const { return loaded_.parameter_count; }
  int64_t step() const { return loaded_.metadata.step; }
  std::string config() const { return loaded_.config_yaml; }
  c10::Device device() const { return loaded_.model->parameters().front().device(); }

 private:
  io::LoadedModel loaded_;
};

}  // namespace

void bind_net(py::module_& m) {
  py::class_<PriorBranch>(m, "PriorBranch",
                          "The frozen FoundationStereo prior (FeatureNet + ContextNet at half resolution).")
      .def(py::init<const std::optional<py::object>&, bool, const std::string&>(), py::arg("weights") = py::none(),
           py::arg("attention") = false, py::arg("device") = "cpu",
           "weights: the file tools/convert_foundationstereo.py writes (None: untrained initial weights).")
      .def("forward", &PriorBranch::forward, py::arg("image"),
           "image [B, 3, H, W] (or [3, H, W] tensor, H x W x 3 numpy) RGB uint8 or float 0..255, H and W multiples "
           "of 8: dict(features, hidden, context) each [B, 128, H/8, W/8] (as `fslam prior-features`).")
      .def("__call__", &PriorBranch::forward, py::arg("image"))
      .def("state_dict", &PriorBranch::state_dict, "{name: tensor} of the weights, shared (not copied)");

  py::class_<HybridFlowNet>(m, "HybridFlowNet", "The Hybrid Flow Network of a model file, for inference.")
      .def_static("load", &HybridFlowNet::load, py::arg("path"), py::arg("device") = "cpu",
                  "Loads a training checkpoint or an exported .fslam file (weights checked, eval mode).")
      .def("encode", &HybridFlowNet::encode, py::arg("images"),
           "images [B, N, 3, H, W] (or [N, 3, H, W]) uint8 RGB, H and W multiples of 8: dict(descriptor, hidden, "
           "input) each [B, N, 128, H/8, W/8].")
      .def_property_readonly("prior", &HybridFlowNet::prior, "'foundationstereo' or 'none'")
      .def_property_readonly("parameter_count", &HybridFlowNet::parameter_count)
      .def_property_readonly("step", &HybridFlowNet::step, "training steps behind the weights")
      .def_property_readonly("config", &HybridFlowNet::config, "the model: section (YAML)");
}

}  // namespace fslam::python
