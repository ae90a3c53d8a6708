#include "ba_dispatch.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include "edge_terms_cpu.h"
#include "fslam/ba/bundle_adjustment.h"
#include "fslam/util/check.h"
#include "parallel_for_each.h"

namespace fslam::ba {
namespace {

using fused::kDim;

// One pass (flow or geometry rows) over every (batch, edge) and pixel on the CPU, an edge at a time per thread
// (parallel_for_each.h). Like a CUDA thread, the geometry pass recomputes each pixel's projection: storing it (~230
// bytes per pixel-edge) costs more in fresh pages.
template <typename scalar_t, bool kGeometryRows>
void linearize_cpu(const at::Tensor& geometry, const fused::PixelConstants& c,
                   const fused::LinearizationData<scalar_t>& data) {
  const auto* geo = reinterpret_cast<const fused::EdgeGeometry*>(geometry.data_ptr<uint8_t>());
  const int64_t hw = c.h * c.w, num_edges = geometry.numel() / static_cast<int64_t>(sizeof(fused::EdgeGeometry));
  parallel_for_each(num_edges, [&](int64_t e) {
    const fused::EdgeGeometry& g = geo[e];
    for (int64_t idx = e * hw; idx < (e + 1) * hw; ++idx) {
      fused::FlowPixel f = fused::project_pixel_at(g, idx, c, data);
      if constexpr (kGeometryRows) {
        fused::linearize_geometry_pixel(g, f, idx, c, data, fused::rows_at(data, idx, c.rows));
      } else {
        fused::linearize_flow_pixel(g, f, idx, c, data, fused::rows_at(data, idx, c.rows));
      }
    }
  });
}

// Per-edge sums over its pixels (edge_terms_cpu.h): h_out [BE, 3, 6, 6] (ii, ij, jj), v_out [BE, 2, 6], and the
// per-pixel terms of `data`.
template <typename scalar_t>
void accumulate_edges(const fused::PixelTermData<scalar_t>& data, int64_t num_edges, int64_t hw, int64_t rows,
                      double* h_out, double* v_out) {
  parallel_for_each(num_edges, [&](int64_t e) {
    edge_terms_cpu(data, e, hw, rows, h_out + e * 3 * kDim * kDim, v_out + e * 2 * kDim);
  });
}

}  // namespace

bool fused_supports(const at::Device& device) {
  return device.is_cpu() || (device.is_cuda() && fused_cuda_compiled());
}

template <typename T>
void linearize_flow(const at::Tensor& geometry, const fused::PixelConstants& constants,
                    const fused::LinearizationData<T>& data, int64_t pixels) {
  if (geometry.is_cuda()) return linearize_flow_cuda(geometry, constants, data, pixels);
  FSLAM_CHECK(geometry.is_cpu(), "fused BA linearisation: unsupported device ", geometry.device());
  linearize_cpu<T, false>(geometry, constants, data);
}

template <typename T>
void linearize_geometry(const at::Tensor& geometry, const fused::PixelConstants& constants,
                        const fused::LinearizationData<T>& data, int64_t pixels) {
  if (geometry.is_cuda()) return linearize_geometry_cuda(geometry, constants, data, pixels);
  FSLAM_CHECK(geometry.is_cpu(), "fused BA linearisation: unsupported device ", geometry.device());
  linearize_cpu<T, true>(geometry, constants, data);
}

template <typename T>
void edge_terms(const at::Tensor& like, const fused::PixelTermData<T>& data, int64_t edges, int64_t hw, int64_t rows,
                double* h_out, double* v_out) {
  if (like.is_cuda()) return edge_terms_cuda(like, data, edges, hw, rows, h_out, v_out);
  FSLAM_CHECK(like.is_cpu(), "fused BA assembly: unsupported device ", like.device());
  accumulate_edges<T>(data, edges, hw, rows, h_out, v_out);
}

ReducedSystem assemble_fused(const Linearization& lin, const at::Tensor& eta, const SystemLayout& layout,
                             const BaOptions& options) {
  const PackedEdgeTerms terms = edge_terms_fused(lin);
  if (lin.residual.is_cuda()) {
    // ATen's index_add sums the kernel's blocks on the GPU (atomics: not bit-reproducible run to run).
    return reduce_edge_terms(terms.unpack(), lin.corner_index, lin.corner_weight, eta, layout, options);
  }
  return reduce_edge_terms_cpu(terms, lin.corner_index, lin.corner_weight, eta, layout, options);
}

template void linearize_flow<float>(const at::Tensor&, const fused::PixelConstants&,
                                    const fused::LinearizationData<float>&, int64_t);
template void linearize_flow<double>(const at::Tensor&, const fused::PixelConstants&,
                                     const fused::LinearizationData<double>&, int64_t);
template void linearize_geometry<float>(const at::Tensor&, const fused::PixelConstants&,
                                        const fused::LinearizationData<float>&, int64_t);
template void linearize_geometry<double>(const at::Tensor&, const fused::PixelConstants&,
                                         const fused::LinearizationData<double>&, int64_t);
template void edge_terms<float>(const at::Tensor&, const fused::PixelTermData<float>&, int64_t, int64_t, int64_t,
                                double*, double*);
template void edge_terms<double>(const at::Tensor&, const fused::PixelTermData<double>&, int64_t, int64_t, int64_t,
                                 double*, double*);

}  // namespace fslam::ba
