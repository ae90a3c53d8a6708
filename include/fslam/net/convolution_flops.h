// The arithmetic a piece of work spends in 2-D convolutions, and the rate this machine reaches on one, so that
// benchmark figures taken on different CPUs can be compared as a fraction of each machine's own measured peak
// (`fslam bench train`).
//
// A ConvolutionFlopCounter observes, while it is alive and on every thread, LibTorch's `aten::convolution` (forward)
// and `aten::convolution_backward` calls and sums their multiply-adds ×2: forward
// 2·N·C_out·H_out·W_out·(C_in/g)·k_h·k_w; the backward the same once per gradient it computes (input, weight). Bias
// additions and everything that is not a convolution are left out, so the figure is a lower bound of the step's
// arithmetic.
#pragma once

#include <c10/core/Device.h>

#include <cstdint>

namespace fslam::net {

class ConvolutionFlopCounter {
 public:
  ConvolutionFlopCounter();
  ~ConvolutionFlopCounter();
  ConvolutionFlopCounter(const ConvolutionFlopCounter&) = delete;
  ConvolutionFlopCounter& operator=(const ConvolutionFlopCounter&) = delete;

  double forward_flops() const;
  double backward_flops() const;
};

// GFLOP/s of a 3×3 float32 convolution with 128 → 128 channels on a batch of 8 maps of 64×64 on `device` with the
// current intra-op threads: the best of `repeats` calls after a warm-up. Its shape is that of the update operator's
// convolutions, which are most of a training step's arithmetic.
double measured_convolution_gflops(const c10::Device& device, int64_t repeats = 5);

}  // namespace fslam::net
