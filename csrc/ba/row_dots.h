// Dot products of float64 rows for the CPU assembly of the normal equations (edge_terms_cpu.cpp's pose blocks,
// fused_cpu.cpp's Schur fill): eight independent partial sums per product, in one fixed order, so that the vector
// units run them and the result does not depend on the thread count. The callers are compiled for AVX-512,
// AVX2 + FMA and the baseline (FSLAM_BA_VECTOR_CLONES), so results differ between CPUs by rounding only.
#pragma once

#include <cstdint>

// The vector builds of a function: AVX-512, AVX2 + FMA and the baseline on x86-64 (the loader picks the widest the
// CPU has); elsewhere the compiler's one build.
#if defined(__x86_64__)
#define FSLAM_BA_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define FSLAM_BA_VECTOR_CLONES
#endif

namespace fslam::ba {

// Σ_i x[i]·y[i]: eight partial sums over the whole groups of eight, combined pairwise, then the tail in order.
// Inlined into each caller's vector build.
[[gnu::always_inline]] inline double lane_dot(const double* x, const double* y, int64_t n) {
  constexpr int kLanes = 8;
  const int64_t whole = n - n % kLanes;
  double lanes[kLanes] = {};
  for (int64_t i = 0; i < whole; i += kLanes) {
    for (int j = 0; j < kLanes; ++j) lanes[j] += x[i + j] * y[i + j];
  }
  double sum = ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) + ((lanes[4] + lanes[5]) + (lanes[6] + lanes[7]));
  for (int64_t i = whole; i < n; ++i) sum += x[i] * y[i];
  return sum;
}

// out[k·cols + l] = Σ_x a[k·n + x]·b[l·n + x] for k < rows, l < cols (a: [rows, n], b: [cols, n], row-major).
void row_dots(const double* a, const double* b, int64_t rows, int64_t cols, int64_t n, double* out);

}  // namespace fslam::ba
