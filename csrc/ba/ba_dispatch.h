// Device dispatch of the fused BA implementation (private to fslam_ba), as corr_dispatch.h is the correlation's:
// the one place that picks our CPU loops (at::parallel_for over edges) or our CUDA kernels (ba_cuda_kernels.cu),
// both running the per-(edge, pixel) code of fused_pixel.h, on the pointers their callers have prepared
// (fused_linearize.cpp, fused_cpu.cpp). The device is that of the tensor argument; one other than CPU or CUDA is an
// error, never a fallback. Which implementation runs (Implementation::kTorch or kFused) is the caller's option
// (bundle_adjustment.cpp); fused_supports (bundle_adjustment.h, defined in ba_dispatch.cpp) says where kFused runs.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "edge_terms.h"
#include "fslam/ba/options.h"
#include "fused_pixel.h"
#include "residuals.h"
#include "system_assembly.h"
#include "system_layout.h"

namespace fslam::ba {

// The two passes of linearize_fused over `pixels` = B·E·hw (`geometry`: the B·E EdgeGeometry as contiguous bytes
// on the device that runs them). T is float or double.
template <typename T>
void linearize_flow(const at::Tensor& geometry, const fused::PixelConstants& constants,
                    const fused::LinearizationData<T>& data, int64_t pixels);
template <typename T>
void linearize_geometry(const at::Tensor& geometry, const fused::PixelConstants& constants,
                        const fused::LinearizationData<T>& data, int64_t pixels);

// The per-edge Hessian blocks (h_out [edges, 3, 6, 6], v_out [edges, 2, 6]) and the per-pixel terms of `data`, on
// the device of `like` (edge_terms_fused prepares them).
template <typename T>
void edge_terms(const at::Tensor& like, const fused::PixelTermData<T>& data, int64_t edges, int64_t hw, int64_t rows,
                double* h_out, double* v_out);

// assemble_fused (system_assembly.h) is defined in ba_dispatch.cpp: the kernels' per-edge terms (edge_terms_fused)
// summed on a GPU by ATen (reduce_edge_terms), on the CPU by this fixed-order float64 reduction (fused_cpu.cpp; also
// the end of the direct assembly, fused_direct.h). corner_index / corner_weight: the geometry rows' corners
// [B, E, hw, 4] (Linearization), ignored without geometry.
ReducedSystem reduce_edge_terms_cpu(const PackedEdgeTerms& terms, const at::Tensor& corner_index,
                                    const at::Tensor& corner_weight, const at::Tensor& eta, const SystemLayout& layout,
                                    const BaOptions& options);

// The CUDA halves (ba_cuda_dispatch.cpp): they run the kernels of ba_cuda_kernels.cu on the current stream of the
// tensors' device, uploading nothing but the per-edge geometry. In a build without CUDA kernels every function but
// fused_cuda_compiled() throws fslam::Error.

// Whether this build has the CUDA kernels linked in.
bool fused_cuda_compiled();

template <typename T>
void linearize_flow_cuda(const at::Tensor& geometry, const fused::PixelConstants& constants,
                         const fused::LinearizationData<T>& data, int64_t pixels);
template <typename T>
void linearize_geometry_cuda(const at::Tensor& geometry, const fused::PixelConstants& constants,
                             const fused::LinearizationData<T>& data, int64_t pixels);
template <typename T>
void edge_terms_cuda(const at::Tensor& like, const fused::PixelTermData<T>& data, int64_t edges, int64_t hw,
                     int64_t rows, double* h_out, double* v_out);

}  // namespace fslam::ba
