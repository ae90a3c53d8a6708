// One edge's terms of the normal equations on the CPU: each pixel's terms (fused::pixel_terms: E blocks, C, w and
// the geometry rows' sample terms) and the pose blocks H_ii = Σ J_iᵀ·W·J_i, H_ij = Σ J_iᵀ·W·J_j, H_jj = Σ J_jᵀ·W·J_j
// and v = (Σ J_iᵀ·W·r, Σ J_jᵀ·W·r) over the edge's rows of weight > 0.
//
// The pose blocks: the rows of weight > 0 are packed, in row order, into chunks of float64 columns (a structure of
// arrays), and each needed entry (the upper triangles of H_ii and H_jj, all of H_ij, v: 90) is a dot product of two
// columns with eight independent partial sums — vector registers, where a row-by-row outer product keeps 120
// accumulators in memory and is bound by a store per multiply-add. The sums run in one fixed order, so the result
// does not depend on the thread count. The dot products are compiled for AVX-512, AVX2 + FMA and the baseline; the
// loader picks the widest the CPU has, so results differ between CPUs by rounding only. (The CUDA kernels sum per
// pixel, fused::accumulate_hessian_group.)
#pragma once

#include <cstdint>

#include "fused_pixel.h"

namespace fslam::ba {

// An edge's pose blocks from its rows of weight > 0, fed in row order (add), then written out (finish).
class PoseBlockSums {
 public:
  static constexpr int64_t kChunk = 128;  // rows per chunk: its 14 columns (14 kB) and their weighted copies stay in L1
  // A chunk's columns: J_i (6), J_j (6), r, W.
  static constexpr int kResidual = 12, kWeight = 13, kColumns = 14;
  static constexpr int kSums = 90;  // the entries (k, l ≥ k) of [W·J]ᵀ·[J, r]: Σ_{k<12} (13 − k)

  template <typename T>
  void add(const T* jac_pose_i, const T* jac_pose_j, double residual, double weight) {
    for (int k = 0; k < fused::kDim; ++k) {
      columns_[k * kChunk + count_] = static_cast<double>(jac_pose_i[k]);
      columns_[(fused::kDim + k) * kChunk + count_] = static_cast<double>(jac_pose_j[k]);
    }
    columns_[kResidual * kChunk + count_] = residual;
    columns_[kWeight * kChunk + count_] = weight;
    if (++count_ == kChunk) flush();
  }

  // h [3, 6, 6] (ii, ij, jj, row-major; ii and jj symmetric) and v [2, 6], overwritten.
  void finish(double h[108], double v[12]);

 private:
  void flush();

  alignas(64) double columns_[kColumns * kChunk];
  double acc_[kSums] = {};
  int64_t count_ = 0;
};

// Edge `be` of `data` (hw pixels of `rows` rows each): h [3, 6, 6] and v [2, 6] (PoseBlockSums::finish) are
// overwritten, as are the edge's per-pixel outputs in `data`. Rows of weight 0 are left out (their Jacobians need
// not be finite).
template <typename T>
void edge_terms_cpu(const fused::PixelTermData<T>& data, int64_t be, int64_t hw, int64_t rows, double h[108],
                    double v[12]);

}  // namespace fslam::ba
