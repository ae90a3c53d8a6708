// Test support shared by every layer's tests: numerical Jacobians, gradient checks; the data paths of test_files.h.
#pragma once

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/cuda.h>

#include <filesystem>
#include <functional>
#include <string>

#include "test_files.h"

// Skips the test, visibly, when no CUDA device is present (scripts/device_check.sh fails on such a skip).
#define FSLAM_REQUIRE_CUDA()                                                               \
  do {                                                                                     \
    if (!torch::cuda::is_available()) GTEST_SKIP() << "no CUDA device: CUDA test not run"; \
  } while (false)

namespace fslam::testing {

using TensorFunction = std::function<at::Tensor(const at::Tensor&)>;

// Central-difference Jacobian of f at x: [f(x).numel(), x.numel()], in float64. `x` is not modified.
at::Tensor numeric_jacobian(const TensorFunction& f, const at::Tensor& x, double step = 1e-6);

// Jacobian of f at x by reverse-mode autograd, one backward pass per output element: same layout.
at::Tensor autograd_jacobian(const TensorFunction& f, const at::Tensor& x);

// max|a − b| / max(max|b|, floor): the relative error measure of every Jacobian test.
double relative_error(const at::Tensor& a, const at::Tensor& b, double floor = 1e-12);

// The message of the fslam::Error that `action` throws ("" when it throws none; another exception propagates).
std::string error_of(const std::function<void()>& action);

}  // namespace fslam::testing
