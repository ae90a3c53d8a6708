// Argument checks on tensor values (index ranges, finiteness) that cost no host synchronisation. The core's entry
// points (correlation, projection, BA) run every iteration of every update; reading a condition back from a GPU
// would stall the device's queue at each of them, so there the condition is asserted on the device instead.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

namespace fslam::device {

// `holds`: a one-element bool tensor, on the device of the values it checks. On the CPU, where reading it costs
// nothing, throws fslam::Error(message) when it is false. On a GPU it is asserted without waiting
// (at::_assert_async): a false value stops the run at the device's next synchronisation with a device-side assert
// (the check's message shows only on the CPU).
void check_values(const at::Tensor& holds, const std::string& message);

}  // namespace fslam::device
