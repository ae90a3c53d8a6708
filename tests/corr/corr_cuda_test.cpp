// CUDA kernels against the CPU kernels on the same inputs (float32, and float16/bfloat16 inputs with float32
// accumulation). Skipped, visibly, when no CUDA device is present.
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>
#include <torch/cuda.h>

#include "corr_test_utils.h"
#include "fslam/corr/alt_corr_block.h"
#include "fslam/corr/corr_block.h"
#include "fslam/corr/corr_lookup.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::corr {
namespace {

using fslam::testing::relative_error;
using testing::random_coords;
using testing::random_normal;

struct Grads {
  at::Tensor out, a, b;
};

template <typename F>
Grads run(F&& f, const at::Tensor& a, const at::Tensor& b, const at::Tensor& grad_out) {
  const at::Tensor x = a.detach().requires_grad_(true), y = b.detach().requires_grad_(true);
  const at::Tensor out = f(x, y);
  const auto grads = torch::autograd::grad({out}, {x, y}, {grad_out.to(out.scalar_type())});
  return {out.detach().cpu().to(at::kFloat), grads[0].cpu().to(at::kFloat), grads[1].cpu().to(at::kFloat)};
}

// Tolerances relative to the largest magnitude: float32 differs from the CPU only in summation order;
// float16/bfloat16 inputs are rounded (the CPU reference gets the same rounded inputs) and outputs stored in the
// reduced type.
double tolerance(at::ScalarType type) {
  return type == at::kFloat ? 1e-5 : (type == at::kHalf ? 4e-3 : 3e-2);
}

TEST(CorrCuda, LookupMatchesCpu) {
  FSLAM_REQUIRE_CUDA();
  for (const at::ScalarType type : {at::kFloat, at::kHalf, at::kBFloat16}) {
    SCOPED_TRACE(c10::toString(type));
    const at::Tensor volume = random_normal({3, 8, 12, 9, 11}, at::kFloat, 50).to(type).to(at::kFloat);
    const at::Tensor coords = random_coords({3}, 8, 12, 4.0, at::kFloat, 51);
    const at::Tensor grad_out = random_normal({3, 49, 8, 12}, at::kFloat, 52).to(type).to(at::kFloat);
    auto lookup = [](const at::Tensor& v, const at::Tensor& c) { return corr_lookup(v, c, 3); };
    const Grads cpu = run(lookup, volume, coords, grad_out);
    const Grads gpu = run(lookup, volume.to(at::kCUDA).to(type), coords.to(at::kCUDA), grad_out.to(at::kCUDA));
    EXPECT_LT(relative_error(gpu.out, cpu.out), tolerance(type));
    EXPECT_LT(relative_error(gpu.a, cpu.a), tolerance(type));
    EXPECT_LT(relative_error(gpu.b, cpu.b), tolerance(type) * 10);
  }
}

TEST(CorrCuda, BlockMatchesCpu) {
  FSLAM_REQUIRE_CUDA();
  const at::Tensor ii = at::tensor({0, 1, 2, 0}, at::kLong), jj = at::tensor({1, 0, 0, 2}, at::kLong);
  const at::Tensor fmaps = random_normal({2, 3, 16, 16, 24}, at::kFloat, 53);
  const at::Tensor coords = random_coords({2, 4}, 16, 24, 4.0, at::kFloat, 54);
  const at::Tensor grad_out = random_normal({2, 4, 196, 16, 24}, at::kFloat, 55);
  auto block = [&](const at::Tensor& f, const at::Tensor& c) { return CorrBlock(f, ii, jj)(c); };
  const Grads cpu = run(block, fmaps, coords, grad_out);
  const Grads gpu = run(block, fmaps.to(at::kCUDA), coords.to(at::kCUDA), grad_out.to(at::kCUDA));
  EXPECT_LT(relative_error(gpu.out, cpu.out), 1e-4);
  EXPECT_LT(relative_error(gpu.a, cpu.a), 1e-4);
  EXPECT_LT(relative_error(gpu.b, cpu.b), 1e-3);
}

TEST(CorrCuda, MemoryEfficientMatchesCpu) {
  FSLAM_REQUIRE_CUDA();
  const at::Tensor ii = at::tensor({0, 0, 1, 2, 1}, at::kLong), jj = at::tensor({1, 2, 0, 0, 2}, at::kLong);
  for (const at::ScalarType type : {at::kFloat, at::kHalf, at::kBFloat16}) {
    SCOPED_TRACE(c10::toString(type));
    const at::Tensor fmaps = random_normal({2, 3, 32, 16, 24}, at::kFloat, 56).to(type).to(at::kFloat);
    const at::Tensor coords = random_coords({2, 5}, 16, 24, 4.0, at::kFloat, 57);
    const at::Tensor grad_out = random_normal({2, 5, 196, 16, 24}, at::kFloat, 58).to(type).to(at::kFloat);
    auto alt = [&](const at::Tensor& f, const at::Tensor& c) { return AltCorrBlock(f)(c, ii, jj); };
    const Grads cpu = run(alt, fmaps, coords, grad_out);
    const Grads gpu = run(alt, fmaps.to(at::kCUDA).to(type), coords.to(at::kCUDA), grad_out.to(at::kCUDA));
    EXPECT_LT(relative_error(gpu.out, cpu.out), tolerance(type));
    EXPECT_LT(relative_error(gpu.a, cpu.a), tolerance(type) * 3);
    EXPECT_LT(relative_error(gpu.b, cpu.b), tolerance(type) * 10);
  }
}

// At the kernels' largest radius, 15, each pixel's 32² corners make one 1024-thread block, which launches only when
// the kernel's registers fit that block (its launch bounds: the review of the CUDA paths, finding 4); radius 16 is
// refused with a message.
TEST(CorrCuda, MemoryEfficientRunsAtTheLargestRadius) {
  FSLAM_REQUIRE_CUDA();
  CorrOptions options;
  options.radius = 15;
  options.levels = 2;
  const at::Tensor ii = at::tensor({0, 1}, at::kLong), jj = at::tensor({1, 0}, at::kLong);
  const at::Tensor fmaps = random_normal({1, 2, 16, 16, 16}, at::kFloat, 59);
  const at::Tensor coords = random_coords({1, 2}, 16, 16, 4.0, at::kFloat, 60);
  const at::Tensor grad_out = random_normal({1, 2, options.channels(), 16, 16}, at::kFloat, 61);
  auto alt = [&](const at::Tensor& f, const at::Tensor& c) { return AltCorrBlock(f, options)(c, ii, jj); };
  const Grads cpu = run(alt, fmaps, coords, grad_out);
  const Grads gpu = run(alt, fmaps.to(at::kCUDA), coords.to(at::kCUDA), grad_out.to(at::kCUDA));
  EXPECT_LT(relative_error(gpu.out, cpu.out), tolerance(at::kFloat));
  EXPECT_LT(relative_error(gpu.a, cpu.a), tolerance(at::kFloat) * 3);
  EXPECT_LT(relative_error(gpu.b, cpu.b), tolerance(at::kFloat) * 10);
  options.radius = 16;
  EXPECT_THROW(AltCorrBlock(fmaps.to(at::kCUDA), options)(coords.to(at::kCUDA), ii.to(at::kCUDA), jj.to(at::kCUDA)),
               Error);
}

TEST(CorrCuda, RejectsMixedDevices) {
  FSLAM_REQUIRE_CUDA();
  const at::Tensor volume = at::zeros({1, 2, 2, 4, 4}, at::TensorOptions().device(at::kCUDA));
  EXPECT_THROW(corr_lookup(volume, at::zeros({1, 2, 2, 2}), 3), Error);
  EXPECT_THROW(corr_lookup(volume.to(at::kDouble), at::zeros({1, 2, 2, 2}, at::kDouble).to(at::kCUDA), 3), Error);
}

}  // namespace
}  // namespace fslam::corr
