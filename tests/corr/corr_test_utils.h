// Inputs shared by the correlation tests: seeded random maps and coordinates.
#pragma once

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <torch/csrc/autograd/autograd.h>

namespace fslam::corr::testing {

inline at::Generator generator(uint64_t seed) {
  return at::detail::createCPUGenerator(seed);
}

// Pixel grid of h×w plus a random displacement of `spread` px: [lead..., h, w, 2], many samples outside the
// image. Coordinates within 1e-3 of an integer are moved off it, so that the one-sided derivative of the bilinear
// interpolant (discontinuous at integers) is compared where both implementations agree on the cell (the
// composite's normalise/unnormalise round trip may move a coordinate across an integer by one ulp).
inline at::Tensor random_coords(at::IntArrayRef lead, int64_t h, int64_t w, double spread, at::ScalarType type,
                                uint64_t seed) {
  at::Generator gen = generator(seed);
  std::vector<int64_t> sizes(lead.begin(), lead.end());
  sizes.push_back(h);
  sizes.push_back(w);
  sizes.push_back(2);
  const at::Tensor ys = at::arange(h, at::kDouble).view({h, 1}).expand({h, w});
  const at::Tensor xs = at::arange(w, at::kDouble).view({1, w}).expand({h, w});
  at::Tensor c = at::stack({xs, ys}, -1) + spread * at::randn(sizes, gen, at::kDouble);
  const at::Tensor near = (c - c.round()).abs() < 1e-3;
  c = at::where(near, c + 2e-3, c);
  return c.to(type);
}

inline at::Tensor random_normal(at::IntArrayRef sizes, at::ScalarType type, uint64_t seed) {
  at::Generator gen = generator(seed);
  return at::randn(sizes, gen, at::kDouble).to(type);
}

// Output and gradients (w.r.t. the feature maps and the coordinates, for the upstream gradient grad_out) of a
// correlation layer `layer(fmaps, coords)`.
struct Result {
  at::Tensor out, fmaps, coords;
};

template <typename F>
Result run(F&& layer, const at::Tensor& fmaps, const at::Tensor& coords, const at::Tensor& grad_out) {
  const at::Tensor f = fmaps.detach().requires_grad_(true), c = coords.detach().requires_grad_(true);
  const at::Tensor out = layer(f, c);
  const auto grads = torch::autograd::grad({out}, {f, c}, {grad_out});
  return {out.detach(), grads[0], grads[1]};
}

}  // namespace fslam::corr::testing
