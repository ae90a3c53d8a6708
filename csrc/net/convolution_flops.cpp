#include "fslam/net/convolution_flops.h"

#include <ATen/ATen.h>
#include <ATen/record_function.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <mutex>

#include "fslam/net/benchmark_support.h"
#include "fslam/util/check.h"

namespace fslam::net {
namespace {

// One counter at a time (the callback is global); doubles accumulated under a mutex.
std::mutex mutex;
double forward_total = 0, backward_total = 0;
at::CallbackHandle flop_callback = 0;

double product(c10::IntArrayRef sizes, size_t from) {
  double p = 1;
  for (size_t k = from; k < sizes.size(); ++k) p *= static_cast<double>(sizes[k]);
  return p;
}

// 2 · output elements · (input channels / groups) · kernel elements, from the output's and the weight's sizes
// (weight [C_out, C_in/g, k...], output [N, C_out, spatial...]).
double convolution_flops(c10::IntArrayRef output, c10::IntArrayRef weight) {
  return 2.0 * product(output, 0) * product(weight, 1);
}

std::unique_ptr<at::ObserverContext> on_start(const at::RecordFunction& fn) {
  const char* name = fn.name();
  const bool forward = std::strcmp(name, "aten::convolution") == 0;
  const bool backward = !forward && std::strcmp(name, "aten::convolution_backward") == 0;
  if (!forward && !backward) return nullptr;
  const auto inputs = fn.inputs();
  if (forward) {
    // convolution(input, weight, bias, stride, padding, dilation, transposed, output_padding, groups)
    if (inputs.size() < 9 || !inputs[0].isTensor() || !inputs[1].isTensor()) return nullptr;
    const at::Tensor& input = inputs[0].toTensor();
    const at::Tensor& weight = inputs[1].toTensor();
    if (inputs[6].toBool() || input.dim() != 4) return nullptr;  // transposed or not 2-D: not ours
    const auto stride = inputs[3].toIntVector(), padding = inputs[4].toIntVector(), dilation = inputs[5].toIntVector();
    // A one-element list applies to both dimensions (conv2d(x, w, b, 2) passes stride {2}).
    auto at_dim = [](const std::vector<int64_t>& v, size_t d) { return v.size() == 1 ? v[0] : v.at(d); };
    std::vector<int64_t> output = {input.size(0), weight.size(0)};
    for (size_t d = 0; d < 2; ++d) {
      const int64_t extent =
          input.size(2 + d) + 2 * at_dim(padding, d) - at_dim(dilation, d) * (weight.size(2 + d) - 1) - 1;
      const int64_t step = at_dim(stride, d);
      if (step <= 0) return nullptr;  // LibTorch rejects it after this callback
      output.push_back(extent / step + 1);
    }
    const std::lock_guard<std::mutex> lock(mutex);
    forward_total += convolution_flops(output, weight.sizes());
  } else {
    // convolution_backward(grad_output, input, weight, bias_sizes, stride, padding, dilation, transposed,
    //                      output_padding, groups, output_mask)
    if (inputs.size() < 11 || !inputs[0].isTensor() || !inputs[2].isTensor()) return nullptr;
    const auto mask = inputs[10].toBoolList();
    const double gradients = (mask.get(0) ? 1.0 : 0.0) + (mask.get(1) ? 1.0 : 0.0);
    const std::lock_guard<std::mutex> lock(mutex);
    backward_total += gradients * convolution_flops(inputs[0].toTensor().sizes(), inputs[2].toTensor().sizes());
  }
  return nullptr;
}

}  // namespace

ConvolutionFlopCounter::ConvolutionFlopCounter() {
  const std::lock_guard<std::mutex> lock(mutex);
  FSLAM_CHECK(flop_callback == 0, "ConvolutionFlopCounter: only one counter may be alive at a time");
  forward_total = backward_total = 0;
  flop_callback =
      at::addGlobalCallback(at::RecordFunctionCallback(on_start).needsInputs(true).scopes({at::RecordScope::FUNCTION}));
}

ConvolutionFlopCounter::~ConvolutionFlopCounter() {
  at::removeCallback(flop_callback);
  const std::lock_guard<std::mutex> lock(mutex);
  flop_callback = 0;
}

double ConvolutionFlopCounter::forward_flops() const {
  const std::lock_guard<std::mutex> lock(mutex);
  return forward_total;
}

double ConvolutionFlopCounter::backward_flops() const {
  const std::lock_guard<std::mutex> lock(mutex);
  return backward_total;
}

double measured_convolution_gflops(const c10::Device& device, int64_t repeats) {
  FSLAM_CHECK(repeats >= 1, "measured_convolution_gflops: repeats must be >= 1, got ", repeats);
  const auto options = at::TensorOptions().dtype(at::kFloat).device(device);
  const at::Tensor input = at::randn({8, 128, 64, 64}, options);
  const at::Tensor weight = at::randn({128, 128, 3, 3}, options) / 34.0;
  const at::Tensor bias = at::zeros({128}, options);
  const double flops = convolution_flops({8, 128, 64, 64}, weight.sizes());
  at::NoGradGuard no_grad;
  double best_s = 0;
  for (int64_t r = 0; r <= repeats; ++r) {
    synchronize_device(device);
    const auto start = std::chrono::steady_clock::now();
    const at::Tensor out = at::conv2d(input, weight, bias, 1, 1);
    synchronize_device(device);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (r > 0) best_s = (r == 1) ? s : std::min(best_s, s);  // r = 0 warms up
  }
  return flops / best_s / 1e9;
}

}  // namespace fslam::net
