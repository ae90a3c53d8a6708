// Argument checks on tensor values: on the CPU they read the condition and throw the caller's message (on a GPU they
// are asserted on the device, which only a GPU run shows).
#include "fslam/device/value_check.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <string>

#include "fslam/util/check.h"

namespace fslam::device {
namespace {

TEST(CheckValues, OnTheCpuAFalseConditionThrowsTheMessage) {
  const at::Tensor indices = at::tensor({0, 2, 5}, at::kLong);
  EXPECT_NO_THROW(check_values(((indices >= 0) & (indices < 6)).all(), "unused"));
  try {
    check_values(((indices >= 0) & (indices < 5)).all(), "ii must index frames in [0, 5)");
    FAIL() << "index 5 of 5 frames passed";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "ii must index frames in [0, 5)");
  }
}

}  // namespace
}  // namespace fslam::device
