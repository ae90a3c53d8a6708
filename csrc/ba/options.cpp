#include "fslam/ba/options.h"

#include <cmath>
#include <sstream>

#include "fslam/util/check.h"

namespace fslam::ba {

void BaOptions::check() const {
  const std::string message = [&]() -> std::string {
    std::ostringstream out;
    auto finite_at_least = [&](const char* name, double value, double low, bool strict) {
      if (!std::isfinite(value) || (strict ? !(value > low) : !(value >= low))) {
        out << "ba option " << name << " = " << value << " must be " << (strict ? "> " : "≥ ") << low;
        return false;
      }
      return true;
    };
    if (steps < 1) {
      out << "ba option steps = " << steps << " must be ≥ 1";
      return out.str();
    }
    if (fixed_poses < 0) {
      out << "ba option fixed_poses = " << fixed_poses << " must be ≥ 0";
      return out.str();
    }
    if (!finite_at_least("ep", ep, 0.0, false) || !finite_at_least("lm", lm, 0.0, false) ||
        !finite_at_least("eta_factor", eta_factor, 0.0, false) ||
        !finite_at_least("geometry_tau", geometry_tau, 0.0, true) ||
        !finite_at_least("weight_scale", weight_scale, 0.0, true) ||
        !finite_at_least("min_disp", min_disp, 0.0, false) ||
        !finite_at_least("reset_disp_above", reset_disp_above, 0.0, false)) {
      return out.str();
    }
    return {};
  }();
  FSLAM_CHECK(message.empty(), message);
}

Implementation parse_implementation(const std::string& name) {
  if (name == "torch") return Implementation::kTorch;
  if (name == "fused") return Implementation::kFused;
  throw Error("unknown BA implementation '" + name + "' (expected torch or fused)");
}

std::string implementation_name(Implementation implementation) {
  return implementation == Implementation::kTorch ? "torch" : "fused";
}

}  // namespace fslam::ba
