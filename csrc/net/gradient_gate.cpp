#include "fslam/net/gradient_gate.h"

#include <ATen/ATen.h>
#include <torch/csrc/autograd/custom_function.h>

namespace fslam::net {
namespace {

struct GradientGate : public torch::autograd::Function<GradientGate> {
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x, double threshold) {
    ctx->saved_data["threshold"] = threshold;
    return x.view_as(x);
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const double threshold = ctx->saved_data["threshold"].toDouble();
    const at::Tensor& g = grads[0];
    const at::Tensor keep = (g.abs() <= threshold) & ~at::isnan(g);
    return {at::where(keep, g, at::zeros_like(g)), at::Tensor()};
  }
};

}  // namespace

at::Tensor gradient_gate(const at::Tensor& x, double threshold) {
  return threshold > 0 ? GradientGate::apply(x, threshold) : x;
}

}  // namespace fslam::net
