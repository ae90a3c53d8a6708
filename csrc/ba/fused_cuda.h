// The CUDA half of the fused BA implementation, on ATen tensors: uploads nothing but the per-edge geometry, runs
// the kernels of ba_cuda_kernels.cu on the current stream of the tensors' device. In a build without CUDA kernels
// every function but fused_cuda_compiled() throws fslam::Error.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "edge_terms.h"
#include "fused_pixel.h"
#include "fslam/ba/residuals.h"

namespace fslam::ba {

// Whether this build has the CUDA kernels linked in.
bool fused_cuda_compiled();

// The two passes of linearize_fused on CUDA pointers (`geometry`: the EdgeGeometry array as bytes on the device;
// `pixels` = B·E·hw). T is float or double.
template <typename T>
void linearize_flow_cuda(const at::Tensor& geometry, const fused::PixelConstants& constants,
                         const fused::LinearizationData<T>& data, int64_t pixels);
template <typename T>
void linearize_geometry_cuda(const at::Tensor& geometry, const fused::PixelConstants& constants,
                             const fused::LinearizationData<T>& data, int64_t pixels);

// The per-edge Hessian blocks and per-pixel terms of a CUDA linearisation, by our kernels, into `out` (allocated
// by edge_terms_fused on the linearisation's device).
void edge_terms_cuda(const Linearization& lin, const PackedEdgeTerms& out);

}  // namespace fslam::ba
