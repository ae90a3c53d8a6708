#include "test_support.h"

#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include "fslam/util/check.h"

namespace fslam::testing {

at::Tensor numeric_jacobian(const TensorFunction& f, const at::Tensor& x, double step) {
  const at::Tensor base = x.detach().to(at::kDouble).clone();
  const int64_t n_in = base.numel();
  const int64_t n_out = f(base).numel();
  at::Tensor jacobian = at::zeros({n_out, n_in}, base.options());
  for (int64_t k = 0; k < n_in; ++k) {
    // Perturb fresh clones: in-place edits of a shared tensor would corrupt tensors saved by autograd.
    at::Tensor plus = base.clone(), minus = base.clone();
    plus.view(-1)[k] += step;
    minus.view(-1)[k] -= step;
    jacobian.select(1, k).copy_((f(plus).reshape(-1).to(at::kDouble) - f(minus).reshape(-1).to(at::kDouble)) /
                                (2 * step));
  }
  return jacobian;
}

at::Tensor autograd_jacobian(const TensorFunction& f, const at::Tensor& x) {
  const at::Tensor input = x.detach().clone().set_requires_grad(true);
  const at::Tensor output = f(input).reshape(-1);
  at::Tensor jacobian = at::zeros({output.numel(), input.numel()}, input.options().dtype(at::kDouble));
  for (int64_t k = 0; k < output.numel(); ++k) {
    const auto grads = torch::autograd::grad({output[k]}, {input}, {}, /*retain_graph=*/true,
                                             /*create_graph=*/false, /*allow_unused=*/true);
    if (grads[0].defined()) jacobian[k].copy_(grads[0].reshape(-1));
  }
  return jacobian;
}

double relative_error(const at::Tensor& a, const at::Tensor& b, double floor) {
  const at::Tensor ad = a.to(at::kDouble), bd = b.to(at::kDouble);
  const double scale = std::max(bd.abs().max().item<double>(), floor);
  return (ad - bd).abs().max().item<double>() / scale;
}

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

}  // namespace fslam::testing
