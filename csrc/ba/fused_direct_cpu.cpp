#include <ATen/ATen.h>
#include <ATen/Dispatch.h>

#include <vector>

#include "ba_dispatch.h"
#include "edge_terms.h"
#include "edge_terms_cpu.h"
#include "fslam/util/check.h"
#include "fused_direct.h"
#include "fused_pixel.h"
#include "fused_problem.h"
#include "parallel_for_each.h"

namespace fslam::ba {
namespace {

using fused::kDim;

// One pixel's rows (2 flow, then 2 geometry) in the problem's dtype, as the linearisation's arrays would hold them.
template <typename T>
struct PixelScratch {
  T residual[4], weight[4], jac_pose_i[4 * kDim], jac_pose_j[4 * kDim], jac_disp[4], jac_sample[2];
  T corner_weight[4];
  int64_t corner_index[4];
  bool flow_valid, geometry_active = false;
  unsigned char row_support;

  fused::PixelRows<T> rows(bool geometry) {
    return {residual,
            weight,
            jac_pose_i,
            jac_pose_j,
            jac_disp,
            &flow_valid,
            &row_support,
            geometry ? &geometry_active : nullptr,
            geometry ? jac_sample : nullptr,
            geometry ? corner_index : nullptr,
            geometry ? corner_weight : nullptr};
  }
};

// Per frame of each batch element, whether some edge leaving it has a confident valid flow row at the pixel
// (LinearizationData::frame_support): the flow rows' support, OR-ed over the edges in edge order.
template <typename T>
std::vector<unsigned char> frame_support(const FusedProblem& problem, const fused::LinearizationData<T>& in) {
  const fused::PixelConstants& c = problem.constants;
  const int64_t hw = c.h * c.w, edges = problem.batch * c.edges;
  std::vector<unsigned char> row_support(static_cast<size_t>(edges * hw));
  parallel_for_each(edges, [&](int64_t be) {
    const fused::EdgeGeometry& g = problem.geometry[be];
    for (int64_t idx = be * hw; idx < (be + 1) * hw; ++idx) row_support[idx] = fused::flow_row_supported(g, idx, c, in);
  });
  std::vector<unsigned char> support(static_cast<size_t>(problem.batch * c.frames * hw), 0);
  parallel_for_each(problem.batch * c.frames, [&](int64_t bm) {
    const int64_t batch = bm / c.frames, frame = bm % c.frames;
    unsigned char* out = support.data() + bm * hw;
    for (int64_t e = 0; e < c.edges; ++e) {
      if (problem.ii[e] != frame) continue;
      const unsigned char* rows = row_support.data() + (batch * c.edges + e) * hw;
      for (int64_t q = 0; q < hw; ++q) out[q] |= rows[q];
    }
  });
  return support;
}

template <typename T>
DirectStep direct_step(const FusedProblem& problem, const at::Tensor& eta, const SystemLayout& layout,
                       const BaOptions& options) {
  const fused::PixelConstants& c = problem.constants;
  const int64_t b = problem.batch, e = c.edges, hw = c.h * c.w, rows = c.rows, edges = b * e;
  const bool geometry = rows == 4;
  fused::LinearizationData<T> in{};
  in.disps = problem.disps.data_ptr<T>();
  in.target = problem.target.data_ptr<T>();
  in.weight = problem.weight.data_ptr<T>();
  std::vector<unsigned char> support;
  if (geometry) {
    support = frame_support(problem, in);
    in.frame_support = support.data();
  }

  PackedEdgeTerms terms = PackedEdgeTerms::empty(b, e, hw, geometry, at::kCPU);
  const fused::PixelTermData<double> outputs = terms.outputs<double>();
  double* h_out = terms.h.data_ptr<double>();
  double* v_out = terms.v.data_ptr<double>();
  at::Tensor corner_index, corner_weight;
  if (geometry) {
    corner_index = at::empty({b, e, hw, 4}, at::kLong);
    corner_weight = at::empty({b, e, hw, 4}, at::kDouble);
  }
  int64_t* corners = geometry ? corner_index.data_ptr<int64_t>() : nullptr;
  double* corner_w = geometry ? corner_weight.data_ptr<double>() : nullptr;
  std::vector<double> cost(static_cast<size_t>(edges), 0.0);
  std::vector<int64_t> valid(static_cast<size_t>(edges), 0), active(static_cast<size_t>(edges), 0);
  parallel_for_each(edges, [&](int64_t be) {
    const fused::EdgeGeometry& g = problem.geometry[be];
    PixelScratch<T> s;
    const fused::PixelRows<T> slot = s.rows(geometry);
    PoseBlockSums sums;
    double edge_cost = 0.0;
    int64_t edge_valid = 0, edge_active = 0;
    for (int64_t p = 0; p < hw; ++p) {
      const int64_t idx = be * hw + p;
      fused::FlowPixel f = fused::project_pixel_at(g, idx, c, in);
      fused::linearize_flow_pixel(g, f, idx, c, in, slot);
      if (geometry) fused::linearize_geometry_pixel(g, f, idx, c, in, slot);
      // In the order of the step's summary of a Linearization (bundle_adjustment.cpp): its rows, pixel by pixel.
      for (int64_t r = 0; r < rows; ++r) edge_cost += static_cast<double>(s.weight[r]) * s.residual[r] * s.residual[r];
      edge_valid += s.flow_valid;
      edge_active += s.geometry_active;
      fused::store_pixel_terms(be, p, hw,
                               fused::pixel_terms_of(s.residual, s.weight, s.jac_pose_i, s.jac_pose_j, s.jac_disp,
                                                     geometry ? s.jac_sample : nullptr, rows),
                               outputs);
      for (int64_t r = 0; r < rows; ++r) {
        const double w = static_cast<double>(s.weight[r]);
        if (w != 0.0) sums.add(s.jac_pose_i + r * kDim, s.jac_pose_j + r * kDim, static_cast<double>(s.residual[r]), w);
      }
      if (geometry) {
        for (int k = 0; k < 4; ++k) {
          corners[idx * 4 + k] = s.corner_index[k];
          corner_w[idx * 4 + k] = static_cast<double>(s.corner_weight[k]);
        }
      }
    }
    sums.finish(h_out + be * 3 * kDim * kDim, v_out + be * 2 * kDim);
    cost[be] = edge_cost;
    valid[be] = edge_valid;
    active[be] = edge_active;
  });

  DirectStep out;
  out.system = reduce_edge_terms_cpu(terms, corner_index, corner_weight, eta, layout, options);
  out.summary = step_summary_of_edges(cost, valid, active);
  return out;
}

}  // namespace

at::Tensor step_summary_of_edges(const std::vector<double>& cost, const std::vector<int64_t>& valid,
                                 const std::vector<int64_t>& active) {
  double total_cost = 0.0;
  int64_t total_valid = 0, total_active = 0;
  for (size_t k = 0; k < cost.size(); ++k) {
    total_cost += cost[k];
    total_valid += valid[k];
    total_active += active[k];
  }
  return at::tensor({total_cost, static_cast<double>(total_valid), static_cast<double>(total_active)},
                    at::TensorOptions().dtype(at::kDouble));
}

DirectStep assemble_fused_direct_cpu(const at::Tensor& poses, const at::Tensor& disps, const at::Tensor& intrinsics,
                                     const at::Tensor& ii, const at::Tensor& jj, const at::Tensor& target,
                                     const at::Tensor& weight, const at::Tensor& eta, const SystemLayout& layout,
                                     const BaOptions& options) {
  FSLAM_CHECK(disps.device().is_cpu(), "the direct BA assembly runs on CPU tensors (got ", disps.device(), ")");
  const FusedProblem problem = prepare_fused_problem(poses, disps, intrinsics, ii, jj, target, weight, options);
  DirectStep out;
  AT_DISPATCH_FLOATING_TYPES(disps.scalar_type(), "ba_direct_step",
                             [&] { out = direct_step<scalar_t>(problem, eta, layout, options); });
  return out;
}

}  // namespace fslam::ba
