// The fused assembly of the reduced camera system (system_assembly.h): the per-edge terms of our kernels
// (edge_terms_fused: one pass over each edge's pixels accumulates every block of that edge, fused_pixel.h; CPU or
// CUDA by ba_dispatch.h) and, on the CPU, their reduction: the per-frame depth terms, the E blocks, the Schur fill
// and S are summed in a fixed order. All sums are float64 and every output element is reduced by one thread in a
// fixed order, so the result does not depend on the thread count. On a GPU ATen ops sum them (reduce_edge_terms).
#include <ATen/ATen.h>
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>

#include <array>
#include <vector>

#include "ba_dispatch.h"
#include "edge_terms.h"
#include "fslam/util/check.h"
#include "fused_pixel.h"
#include "parallel_for_each.h"
#include "row_dots.h"
#include "system_assembly.h"

namespace fslam::ba {
namespace {
using fused::kDim;
}  // namespace

EdgeTerms PackedEdgeTerms::unpack() const {
  EdgeTerms t;
  t.h_ii = h.select(2, 0);
  t.h_ij = h.select(2, 1);
  t.h_jj = h.select(2, 2);
  t.v_i = v.select(2, 0);
  t.v_j = v.select(2, 1);
  t.e_i = e.select(2, 0);
  t.e_j = e.select(2, 1);
  t.c = c;
  t.w = w;
  if (e_sample.defined()) {
    t.e_sample_i = e_sample.select(2, 0);
    t.e_sample_j = e_sample.select(2, 1);
    t.c_sample = c_sample;
    t.w_sample = w_sample;
  }
  return t;
}

PackedEdgeTerms PackedEdgeTerms::empty(int64_t batch, int64_t edges, int64_t hw, bool geometry,
                                       const at::Device& device) {
  const at::TensorOptions dopts = at::TensorOptions().dtype(at::kDouble).device(device);
  PackedEdgeTerms out;
  out.h = at::empty({batch, edges, 3, kDim, kDim}, dopts);
  out.v = at::empty({batch, edges, 2, kDim}, dopts);
  out.e = at::empty({batch, edges, 2, kDim, hw}, dopts);
  out.c = at::empty({batch, edges, hw}, dopts);
  out.w = at::empty({batch, edges, hw}, dopts);
  if (geometry) {
    out.e_sample = at::empty({batch, edges, 2, hw, kDim}, dopts);
    out.c_sample = at::empty({batch, edges, hw}, dopts);
    out.w_sample = at::empty({batch, edges, hw}, dopts);
  }
  return out;
}

PackedEdgeTerms edge_terms_fused(const Linearization& lin) {
  const int64_t b = lin.residual.size(0), num_edges = lin.residual.size(1), hw = lin.residual.size(2);
  const int64_t rows = lin.residual.size(3);
  const bool geometry = lin.jac_sample.defined();
  PackedEdgeTerms out = PackedEdgeTerms::empty(b, num_edges, hw, geometry, lin.residual.device());
  FSLAM_CHECK(lin.residual.is_cuda() || lin.residual.device().is_cpu(),
              "the fused BA assembly runs on CPU or CUDA tensors (got ", lin.residual.device(),
              "); use implementation=torch on other devices");
  const at::Tensor r = lin.residual.contiguous(), w = lin.weight.contiguous();
  const at::Tensor ji = lin.jac_pose_i.contiguous(), jj = lin.jac_pose_j.contiguous();
  const at::Tensor jd = lin.jac_disp.contiguous();
  const at::Tensor js = geometry ? lin.jac_sample.contiguous() : at::Tensor();
  AT_DISPATCH_FLOATING_TYPES(r.scalar_type(), "ba_accumulate_edges", [&] {
    fused::PixelTermData<scalar_t> data = out.outputs<scalar_t>();
    data.residual = r.data_ptr<scalar_t>();
    data.weight = w.data_ptr<scalar_t>();
    data.jac_pose_i = ji.data_ptr<scalar_t>();
    data.jac_pose_j = jj.data_ptr<scalar_t>();
    data.jac_disp = jd.data_ptr<scalar_t>();
    data.jac_sample = geometry ? js.data_ptr<scalar_t>() : nullptr;
    edge_terms(r, data, b * num_edges, hw, rows, out.h.data_ptr<double>(), out.v.data_ptr<double>());
  });
  return out;
}

ReducedSystem reduce_edge_terms_cpu(const PackedEdgeTerms& terms, const at::Tensor& corner_index_in,
                                    const at::Tensor& corner_weight_in, const at::Tensor& eta,
                                    const SystemLayout& layout, const BaOptions& options) {
  const int64_t b = terms.c.size(0), num_edges = terms.c.size(1), hw = terms.c.size(2);
  const int64_t n = layout.num_frames, p = layout.num_poses;
  const int64_t num_s = static_cast<int64_t>(layout.s_blocks.size());
  const int64_t num_k = static_cast<int64_t>(layout.e_blocks.size());
  const int64_t num_pairs = static_cast<int64_t>(layout.pair_a.size());
  const at::TensorOptions dopts = terms.c.options();
  const at::Tensor &h_e = terms.h, &v_e = terms.v, &e_e = terms.e, &c_e = terms.c, &wz_e = terms.w;
  const at::Tensor &es_e = terms.e_sample, &cs_e = terms.c_sample, &ws_e = terms.w_sample;
  // The geometry rows' terms at the corners of their samples in frame jj[e] (system_assembly.h).
  const bool geometry = terms.e_sample.defined();
  at::Tensor corner_index, corner_weight;
  if (geometry) {
    corner_index = corner_index_in.contiguous();
    corner_weight = corner_weight_in.to(at::kDouble).contiguous();
  }
  const int64_t* corners = geometry ? corner_index.data_ptr<int64_t>() : nullptr;
  const double* corner_w = geometry ? corner_weight.data_ptr<double>() : nullptr;

  // Depth terms per frame, parallel over (batch, frame), each summed by one thread in edge order: the edges
  // leaving the frame, then (geometry) the samples of the edges into it, pixel by pixel and corner by corner.
  std::vector<std::vector<int64_t>> edges_of_frame(n), edges_into_frame(n);
  for (int64_t e = 0; e < num_edges; ++e) {
    edges_of_frame[layout.edge_frame_i[e]].push_back(e);
    if (geometry) edges_into_frame[layout.edge_frame_j[e]].push_back(e);
  }
  at::Tensor c = at::zeros({b, n, hw}, dopts), wz = at::zeros({b, n, hw}, dopts);
  at::Tensor eta_d;
  if (eta.defined()) eta_d = eta.reshape({b, n, hw}).to(at::kDouble).contiguous();
  {
    const double* ce = c_e.data_ptr<double>();
    const double* we = wz_e.data_ptr<double>();
    const double* cs = geometry ? cs_e.data_ptr<double>() : nullptr;
    const double* ws = geometry ? ws_e.data_ptr<double>() : nullptr;
    const double* et = eta_d.defined() ? eta_d.data_ptr<double>() : nullptr;
    double* cp = c.data_ptr<double>();
    double* wp = wz.data_ptr<double>();
    parallel_for_each(b * n, [&](int64_t bm) {
      const int64_t batch = bm / n, frame = bm % n;
      double* sc = cp + bm * hw;
      double* sw = wp + bm * hw;
      for (int64_t e : edges_of_frame[frame]) {
        for (int64_t q = 0; q < hw; ++q) {
          sc[q] += ce[(batch * num_edges + e) * hw + q];
          sw[q] += we[(batch * num_edges + e) * hw + q];
        }
      }
      for (int64_t e : edges_into_frame[frame]) {
        const int64_t be = batch * num_edges + e;
        for (int64_t q = 0; q < hw; ++q) {
          // An inactive geometry row adds exact zeros (most rows, with a classical flow): skipped, same sums.
          if (cs[be * hw + q] == 0.0 && ws[be * hw + q] == 0.0) continue;
          for (int k = 0; k < 4; ++k) {
            const int64_t corner = corners[(be * hw + q) * 4 + k];
            const double weight = corner_w[(be * hw + q) * 4 + k];
            sc[corner] += weight * cs[be * hw + q];
            sw[corner] += weight * ws[be * hw + q];
          }
        }
      }
      for (int64_t q = 0; q < hw; ++q) {
        double total = sc[q] + 1e-7;
        if (et != nullptr) total += options.eta_factor * et[bm * hw + q];
        sc[q] = 1.0 / total;
      }
    });
  }

  // E blocks: contributions in edge order (E_i then E_j of each edge, then the sample terms of the geometry rows,
  // sides 2 and 3, scattered to their corners).
  std::vector<std::vector<std::pair<int64_t, int>>> contributions(num_k);
  for (int64_t e = 0; e < num_edges; ++e) {
    if (layout.edge_e_i[e] >= 0) contributions[layout.edge_e_i[e]].push_back({e, 0});
    if (layout.edge_e_j[e] >= 0) contributions[layout.edge_e_j[e]].push_back({e, 1});
  }
  if (geometry) {
    for (int64_t e = 0; e < num_edges; ++e) {
      if (layout.edge_e_sample_i[e] >= 0) contributions[layout.edge_e_sample_i[e]].push_back({e, 2});
      if (layout.edge_e_sample_j[e] >= 0) contributions[layout.edge_e_sample_j[e]].push_back({e, 3});
    }
  }
  at::Tensor e_blocks = at::zeros({b, num_k, kDim, hw}, dopts);
  {
    const double* ee = e_e.data_ptr<double>();
    const double* es = geometry ? es_e.data_ptr<double>() : nullptr;
    double* eb = e_blocks.data_ptr<double>();
    parallel_for_each(b * num_k, [&](int64_t bk) {
      const int64_t batch = bk / num_k, block = bk % num_k;
      double* out = eb + bk * kDim * hw;
      for (const auto& [e, side] : contributions[block]) {
        const int64_t be = batch * num_edges + e;
        if (side < 2) {
          const double* src = ee + (be * 2 + side) * kDim * hw;
          for (int64_t q = 0; q < kDim * hw; ++q) out[q] += src[q];
          continue;
        }
        const double* src = es + (be * 2 + side - 2) * hw * kDim;
        for (int64_t q = 0; q < hw; ++q) {
          const double* term = src + q * kDim;
          if (term[0] == 0.0 && term[1] == 0.0 && term[2] == 0.0 && term[3] == 0.0 && term[4] == 0.0 && term[5] == 0.0)
            continue;  // an inactive geometry row: exact zeros
          for (int k = 0; k < 4; ++k) {
            const int64_t corner = corners[(be * hw + q) * 4 + k];
            const double weight = corner_w[(be * hw + q) * 4 + k];
            for (int l = 0; l < kDim; ++l) out[l * hw + corner] += weight * src[q * kDim + l];
          }
        }
      }
    });
  }

  // Schur fill per pair and E·C⁻¹·w per block (parallel, each output by one thread). A pair whose S block lies above
  // the diagonal (pose a < pose b) takes the transpose of its mirror's fill instead of its own sums: half the work,
  // and the lower triangle, the one the solver reads (solve_sparse), keeps its sums.
  at::Tensor fill = at::empty({b, num_pairs, kDim, kDim}, dopts);
  const auto upper = [&](int64_t pair) {
    return layout.e_blocks[layout.pair_a[pair]].first < layout.e_blocks[layout.pair_b[pair]].first;
  };
  at::Tensor ecw = at::empty({b, num_k, kDim}, dopts);
  {
    const double* eb = e_blocks.data_ptr<double>();
    const double* qc = c.data_ptr<double>();
    const double* wp = wz.data_ptr<double>();
    double* fp = fill.data_ptr<double>();
    double* ep = ecw.data_ptr<double>();
    parallel_for_each(b * num_pairs, [&](int64_t bp) {
      const int64_t batch = bp / num_pairs, pair = bp % num_pairs;
      if (upper(pair)) return;
      thread_local std::vector<double> scaled;  // one per thread, not one allocation per pair
      scaled.resize(static_cast<size_t>(kDim * hw));
      const int64_t a = layout.pair_a[pair], bb = layout.pair_b[pair];
      const int64_t frame = layout.e_blocks[a].second;
      const double* ea = eb + (batch * num_k + a) * kDim * hw;
      const double* ebb = eb + (batch * num_k + bb) * kDim * hw;
      const double* q = qc + (batch * n + frame) * hw;
      for (int k = 0; k < kDim; ++k) {
        for (int64_t x = 0; x < hw; ++x) scaled[k * hw + x] = ea[k * hw + x] * q[x];
      }
      row_dots(scaled.data(), ebb, kDim, kDim, hw, fp + bp * kDim * kDim);
    });
    for (int64_t bp = 0; bp < b * num_pairs; ++bp) {
      const int64_t batch = bp / num_pairs, pair = bp % num_pairs;
      if (!upper(pair)) continue;
      const double* source = fp + (batch * num_pairs + layout.pair_mirror[pair]) * kDim * kDim;
      double* target = fp + bp * kDim * kDim;
      for (int k = 0; k < kDim; ++k) {
        for (int l = 0; l < kDim; ++l) target[k * kDim + l] = source[l * kDim + k];
      }
    }
    at::parallel_for(0, b * num_k, 1, [&](int64_t begin, int64_t end) {
      for (int64_t bk = begin; bk < end; ++bk) {
        const int64_t batch = bk / num_k, block = bk % num_k;
        const int64_t frame = layout.e_blocks[block].second;
        const double* ea = eb + bk * kDim * hw;
        const double* q = qc + (batch * n + frame) * hw;
        const double* wv = wp + (batch * n + frame) * hw;
        std::array<double, kDim> sum{};
        for (int64_t x = 0; x < hw; ++x) {
          for (int k = 0; k < kDim; ++k) sum[k] += ea[k * hw + x] * q[x] * wv[x];
        }
        std::copy(sum.begin(), sum.end(), ep + bk * kDim);
      }
    });
  }

  // S blocks and g: serial per batch element in a fixed order (edges, then pairs / blocks).
  at::Tensor s_blocks = at::zeros({b, num_s, kDim, kDim}, dopts);
  at::Tensor rhs = at::zeros({b, p, kDim}, dopts);
  {
    const double* he = h_e.data_ptr<double>();
    const double* ve = v_e.data_ptr<double>();
    const double* fp = fill.data_ptr<double>();
    const double* ep = ecw.data_ptr<double>();
    double* sp = s_blocks.data_ptr<double>();
    double* gp = rhs.data_ptr<double>();
    at::parallel_for(0, b, 1, [&](int64_t begin, int64_t end) {
      for (int64_t batch = begin; batch < end; ++batch) {
        double* sb = sp + batch * num_s * kDim * kDim;
        double* gb = gp + batch * p * kDim;
        for (int64_t e = 0; e < num_edges; ++e) {
          const double* h = he + (batch * num_edges + e) * 3 * kDim * kDim;
          const double* hii = h;
          const double* hij = h + kDim * kDim;
          const double* hjj = h + 2 * kDim * kDim;
          for (int k = 0; k < kDim; ++k) {
            for (int l = 0; l < kDim; ++l) {
              if (layout.edge_s_ii[e] >= 0) sb[layout.edge_s_ii[e] * 36 + k * kDim + l] += hii[k * kDim + l];
              if (layout.edge_s_ij[e] >= 0) sb[layout.edge_s_ij[e] * 36 + k * kDim + l] += hij[k * kDim + l];
              if (layout.edge_s_ji[e] >= 0) sb[layout.edge_s_ji[e] * 36 + k * kDim + l] += hij[l * kDim + k];
              if (layout.edge_s_jj[e] >= 0) sb[layout.edge_s_jj[e] * 36 + k * kDim + l] += hjj[k * kDim + l];
            }
          }
          const double* v = ve + (batch * num_edges + e) * 2 * kDim;
          for (int k = 0; k < kDim; ++k) {
            if (layout.edge_pose_i[e] >= 0) gb[layout.edge_pose_i[e] * kDim + k] += v[k];
            if (layout.edge_pose_j[e] >= 0) gb[layout.edge_pose_j[e] * kDim + k] += v[kDim + k];
          }
        }
        for (int64_t pair = 0; pair < num_pairs; ++pair) {
          const double* f = fp + (batch * num_pairs + pair) * kDim * kDim;
          double* target = sb + layout.pair_s[pair] * kDim * kDim;
          for (int q = 0; q < kDim * kDim; ++q) target[q] -= f[q];
        }
        for (int64_t block = 0; block < num_k; ++block) {
          const int64_t pose = layout.e_blocks[block].first;
          for (int k = 0; k < kDim; ++k) gb[pose * kDim + k] -= ep[(batch * num_k + block) * kDim + k];
        }
      }
    });
  }

  ReducedSystem out;
  out.s_blocks = s_blocks;
  out.rhs = rhs;
  out.e_blocks = e_blocks;
  out.inv_c = c;
  out.w_disp = wz;
  return out;
}

}  // namespace fslam::ba
