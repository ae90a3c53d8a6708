#include "row_dots.h"

namespace fslam::ba {

FSLAM_BA_VECTOR_CLONES void row_dots(const double* a, const double* b, int64_t rows, int64_t cols, int64_t n,
                                     double* out) {
  for (int64_t k = 0; k < rows; ++k) {
    for (int64_t l = 0; l < cols; ++l) out[k * cols + l] = lane_dot(a + k * n, b + l * n, n);
  }
}

}  // namespace fslam::ba
