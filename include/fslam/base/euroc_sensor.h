// EuRoC MAV `sensor.yaml` files (OpenCV's `%YAML:1.0` dialect): the one reader of a sensor's extrinsics `T_BS`
// and of a camera's calibration, used by the sequence reader (data/) and by `fslam evaluate` (eval/), and the
// camera's writer (`fslam synth --layout euroc`).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "fslam/base/rigid3.h"

namespace fslam::base {

struct EurocCamera {
  int64_t width = 0, height = 0;                // `resolution`: at most 16384 a side and 2^25 pixels
  std::array<double, 4> intrinsics{};           // fx fy cx cy
  std::optional<std::array<double, 4>> radtan;  // k1 k2 p1 p2 of `distortion_model: radial-tangential`
  Rigid3d body_from_cam;                        // T_BS
};

// A camera's sensor.yaml (mav0/cam0/sensor.yaml): resolution, intrinsics, distortion (radial-tangential or none)
// and T_BS. A missing key, a value that is not a number, a distortion model other than those, or a T_BS whose
// rotation block is no rotation is an error naming the file and the key.
EurocCamera read_euroc_camera(const std::filesystem::path& sensor_yaml);

// Writes `camera` as a camera sensor.yaml that read_euroc_camera reads back exactly (numbers with 17 digits;
// `distortion_model: none` without radtan), atomically.
void write_euroc_camera(const std::filesystem::path& sensor_yaml, const EurocCamera& camera);

// T_BS (sensor → body, row-major 4×4 `data: [...]`) of any sensor.yaml; std::nullopt when the file has no T_BS
// key (an error when it has one that is malformed, or the file is no YAML map).
std::optional<Rigid3d> read_euroc_body_from_sensor(const std::filesystem::path& sensor_yaml);

}  // namespace fslam::base
