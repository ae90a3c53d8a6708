// Argument checks shared by the public ops of fslam_corr (private header).
#pragma once

#include <ATen/ATen.h>

#include <string>

#include "fslam/device/value_check.h"
#include "fslam/util/check.h"

namespace fslam::corr::detail {

inline void check_defined(const at::Tensor& t, const char* op, const char* name) {
  FSLAM_CHECK(t.defined(), op, ": ", name, " is undefined");
}

inline void check_dim(const at::Tensor& t, int64_t dim, const char* op, const char* name, const char* layout) {
  check_defined(t, op, name);
  FSLAM_CHECK(t.dim() == dim, op, ": ", name, " must be ", layout, ", got shape ", t.sizes());
}

inline void check_floating(const at::Tensor& t, const char* op, const char* name) {
  FSLAM_CHECK(at::isFloatingType(t.scalar_type()), op, ": ", name, " must be a floating-point tensor, got ",
              t.scalar_type());
}

inline void check_same_device(const at::Tensor& a, const at::Tensor& b, const char* op, const char* name_a,
                              const char* name_b) {
  FSLAM_CHECK(a.device() == b.device(), op, ": ", name_a, " is on ", a.device(), " but ", name_b, " is on ",
              b.device());
}

// coords have the maps' dtype, or float32 for float16/bfloat16 maps.
inline void check_coords_dtype(const at::Tensor& maps, const at::Tensor& coords, const char* op,
                               const char* maps_name) {
  const at::ScalarType m = maps.scalar_type(), c = coords.scalar_type();
  const bool reduced = m == at::kHalf || m == at::kBFloat16;
  FSLAM_CHECK(reduced ? c == at::kFloat : c == m, op, ": coords must be ", (reduced ? at::kFloat : m), " for ",
              maps_name, " of type ", m, ", got ", c);
}

inline void check_radius(int64_t radius, const char* op) {
  FSLAM_CHECK(radius >= 0, op, ": radius must be >= 0, got ", radius);
}

// ii/jj: int64 [E] with values in [0, N).
inline void check_edges(const at::Tensor& ii, const at::Tensor& jj, int64_t frames, const char* op) {
  check_dim(ii, 1, op, "ii", "[E] int64");
  check_dim(jj, 1, op, "jj", "[E] int64");
  FSLAM_CHECK(ii.scalar_type() == at::kLong && jj.scalar_type() == at::kLong, op, ": ii and jj must be int64, got ",
              ii.scalar_type(), " and ", jj.scalar_type());
  FSLAM_CHECK(ii.size(0) == jj.size(0), op, ": ii has ", ii.size(0), " edges but jj has ", jj.size(0));
  FSLAM_CHECK(ii.size(0) >= 1, op, ": the graph has no edges");
  for (const auto& [t, name] : {std::pair<const at::Tensor&, const char*>{ii, "ii"}, {jj, "jj"}}) {
    device::check_values(((t >= 0) & (t < frames)).all(),
                         std::string(op) + ": " + name + " must index frames in [0, " + std::to_string(frames) + ")");
  }
}

}  // namespace fslam::corr::detail
