#include "fslam/net/autocast.h"

#include <ATen/autocast_mode.h>

#include "fslam/util/check.h"

namespace fslam::net {

at::ScalarType parse_inference_dtype(const std::string& name) {
  if (name == "float32") return at::kFloat;
  if (name == "float16") return at::kHalf;
  if (name == "bfloat16") return at::kBFloat16;
  throw Error("inference dtype must be float32, float16 or bfloat16, got '" + name + "'");
}

std::string inference_dtype_name(at::ScalarType dtype) {
  switch (dtype) {
    case at::kFloat:
      return "float32";
    case at::kHalf:
      return "float16";
    case at::kBFloat16:
      return "bfloat16";
    case at::kDouble:
      return "float64";
    default:
      return c10::toString(dtype);
  }
}

CudaAutocastScope::CudaAutocastScope(at::ScalarType dtype) {
  FSLAM_CHECK(dtype == at::kFloat || dtype == at::kHalf || dtype == at::kBFloat16,
              "CUDA autocast: dtype must be float32, float16 or bfloat16, got ", c10::toString(dtype));
  if (dtype == at::kFloat) return;
  previous_enabled_ = at::autocast::is_autocast_enabled(at::kCUDA);
  previous_dtype_ = at::autocast::get_autocast_dtype(at::kCUDA);
  at::autocast::set_autocast_enabled(at::kCUDA, true);
  at::autocast::set_autocast_dtype(at::kCUDA, dtype);
  at::autocast::increment_nesting();
  active_ = true;
}

CudaAutocastScope::~CudaAutocastScope() {
  if (!active_) return;
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  at::autocast::set_autocast_enabled(at::kCUDA, previous_enabled_);
  at::autocast::set_autocast_dtype(at::kCUDA, previous_dtype_);
}

}  // namespace fslam::net
