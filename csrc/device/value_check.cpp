#include "fslam/device/value_check.h"

#include <ATen/ATen.h>

#include "fslam/util/check.h"

namespace fslam::device {

void check_values(const at::Tensor& holds, const std::string& message) {
  if (holds.device().is_cpu()) {
    FSLAM_CHECK(holds.item<bool>(), message);
  } else {
    at::_assert_async(holds, message);
  }
}

}  // namespace fslam::device
