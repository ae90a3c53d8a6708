#include "fslam/corr/corr_options.h"

#include <cmath>

#include "fslam/corr/options_table.h"

namespace fslam::corr {

const util::OptionTable<CorrOptions>& corr_options_table() {
  static const util::OptionTable<CorrOptions> table = [] {
    util::OptionTable<CorrOptions> t;
    t.add("radius", &CorrOptions::radius, "correlation window half-size (grid px)",
          util::in_range<int64_t>(0, kMaxCorrRadius))
        .add("levels", &CorrOptions::levels, "correlation pyramid levels", util::in_range<int64_t>(1, kMaxCorrLevels))
        .add_enum("scale", &CorrOptions::scale,
                  {{"droid", CorrScale::kDroid}, {"inv_sqrt_dim", CorrScale::kInvSqrtDim}},
                  "droid (both maps / 4) | inv_sqrt_dim (1/sqrt(C))");
    return t;
  }();
  return table;
}

void CorrOptions::check() const {
  corr_options_table().check(*this, "corr");
}

double CorrOptions::factor(int64_t channels) const {
  return scale == CorrScale::kDroid ? 1.0 / 16.0 : 1.0 / std::sqrt(static_cast<double>(channels));
}

}  // namespace fslam::corr
