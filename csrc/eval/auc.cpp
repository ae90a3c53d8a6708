#include "fslam/eval/auc.h"

#include <algorithm>
#include <cmath>

#include "fslam/util/check.h"

namespace fslam::eval {

AucDefinition parse_auc_definition(const std::string& name) {
  if (name == "normalized") return AucDefinition::kNormalized;
  if (name == "droid") return AucDefinition::kDroidSum;
  throw Error("unknown AUC definition '" + name + "' (expected normalized or droid)");
}

double ate_auc(const std::vector<std::optional<double>>& errors_m, double tau_m, AucDefinition definition) {
  FSLAM_CHECK(tau_m > 0 && std::isfinite(tau_m), "ate_auc: tau must be > 0, got ", tau_m);
  FSLAM_CHECK(!errors_m.empty(), "ate_auc: no sequences");
  double sum = 0;
  for (const auto& e : errors_m) {
    if (!e) continue;
    FSLAM_CHECK(std::isfinite(*e) && *e >= 0, "ate_auc: invalid error ", *e);
    sum += definition == AucDefinition::kNormalized ? std::max(0.0, 1.0 - *e / tau_m)
                                                     : std::max(0.0, 100.0 * tau_m - 100.0 * *e);
  }
  return definition == AucDefinition::kNormalized ? sum / static_cast<double>(errors_m.size()) : sum;
}

}  // namespace fslam::eval
