#include "edge_terms_cpu.h"

#include "fslam/util/check.h"
#include "row_dots.h"

namespace fslam::ba {
namespace {

using fused::kDim;

constexpr int64_t kChunk = PoseBlockSums::kChunk;
constexpr int kWeighted = 12;  // W·J_i, W·J_j
constexpr int kResidualColumn = PoseBlockSums::kResidual, kWeightColumn = PoseBlockSums::kWeight;

// acc += the dot products ⟨W·column_k, column_l⟩ (k < 12, 12 ≥ l ≥ k, in that order) over the first `length`
// entries of the columns.
FSLAM_BA_VECTOR_CLONES void chunk_dots(const double* columns, int64_t length, double* acc) {
  alignas(64) double weighted[kWeighted * kChunk];
  const double* w = columns + kWeightColumn * kChunk;
  for (int k = 0; k < kWeighted; ++k) {
    for (int64_t n = 0; n < length; ++n) weighted[k * kChunk + n] = w[n] * columns[k * kChunk + n];
  }
  int out = 0;
  for (int k = 0; k < kWeighted; ++k) {
    for (int l = k; l <= kResidualColumn; ++l, ++out)
      acc[out] += lane_dot(weighted + k * kChunk, columns + l * kChunk, length);
  }
}

}  // namespace

void PoseBlockSums::flush() {
  if (count_ > 0) chunk_dots(columns_, count_, acc_);
  count_ = 0;
}

void PoseBlockSums::finish(double h[108], double v[12]) {
  flush();
  // acc's (k, l ≥ k) into the blocks: l = 12 is v; otherwise ii (k, l < 6), ij (k < 6 ≤ l), jj (6 ≤ k).
  int out = 0;
  for (int k = 0; k < kWeighted; ++k) {
    for (int l = k; l <= kResidualColumn; ++l, ++out) {
      const double value = acc_[out];
      if (l == kResidualColumn) {
        v[k] = value;
      } else if (l < kDim) {
        h[k * kDim + l] = h[l * kDim + k] = value;
      } else if (k < kDim) {
        h[36 + k * kDim + (l - kDim)] = value;
      } else {
        h[72 + (k - kDim) * kDim + (l - kDim)] = h[72 + (l - kDim) * kDim + (k - kDim)] = value;
      }
    }
  }
}

template <typename T>
void edge_terms_cpu(const fused::PixelTermData<T>& data, int64_t be, int64_t hw, int64_t rows, double h[108],
                    double v[12]) {
  FSLAM_CHECK(rows >= 1, "edge_terms_cpu: rows per pixel must be ≥ 1, got ", rows);
  PoseBlockSums sums;
  // The rows of weight > 0, in row order.
  for (int64_t p = 0; p < hw; ++p) {
    fused::pixel_terms(be, p, hw, rows, data);
    for (int64_t r = 0; r < rows; ++r) {
      const int64_t row = (be * hw + p) * rows + r;
      const double w = static_cast<double>(data.weight[row]);
      if (w == 0.0) continue;
      sums.add(data.jac_pose_i + row * kDim, data.jac_pose_j + row * kDim, static_cast<double>(data.residual[row]), w);
    }
  }
  sums.finish(h, v);
}

template void edge_terms_cpu<float>(const fused::PixelTermData<float>&, int64_t, int64_t, int64_t, double*, double*);
template void edge_terms_cpu<double>(const fused::PixelTermData<double>&, int64_t, int64_t, int64_t, double*, double*);

}  // namespace fslam::ba
