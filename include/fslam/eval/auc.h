// ETH3D-SLAM-style area under the cumulative ATE curve over a list of sequences.
//
// The paper's values (16.7-24.8) are not in [0, 1], so its exact definition is unknown (DESIGN.md §7); both
// candidates are offered and reported as unverified against the paper:
// - kNormalized: mean over sequences of max(0, 1 − e/τ), in [0, 1] (τ in metres);
// - kDroidSum:   Σ over sequences of max(0, τ − e) with e and τ in centimetres (DROID-SLAM's sum; the area under
//                "number of sequences with ATE <= x" for x ∈ [0, τ]).
// A failed or missing sequence (no value) counts as 0 in both.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace fslam::eval {

enum class AucDefinition { kNormalized, kDroidSum };
AucDefinition parse_auc_definition(const std::string& name);  // "normalized", "droid"

// errors_m: ATE RMSE per sequence in metres, std::nullopt for failed/missing. tau_m > 0 in metres.
double ate_auc(const std::vector<std::optional<double>>& errors_m, double tau_m,
               AucDefinition definition = AucDefinition::kNormalized);

}  // namespace fslam::eval
