#include "fslam/base/euroc_sensor.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "fslam/base/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace fs = std::filesystem;

namespace {

YAML::Node load_opencv_yaml(const fs::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in.good(), path.string(), ": cannot open file");
  std::stringstream text;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("%YAML", 0) == 0) continue;  // OpenCV's "%YAML:1.0" directive is not YAML 1.2
    text << line << "\n";
  }
  YAML::Node node;
  try {
    node = YAML::Load(text.str());
  } catch (const YAML::Exception& error) {
    throw Error(detail::concat(path.string(), ": invalid YAML: ", error.what()));
  }
  FSLAM_CHECK(node.IsMap(), path.string(), ": not a YAML map of sensor keys");
  return node;
}

std::vector<double> yaml_numbers(const YAML::Node& node, const fs::path& path, const std::string& key, size_t n) {
  FSLAM_CHECK(node && node.IsSequence(), path.string(), ": key '", key, "' missing or not a list");
  FSLAM_CHECK(node.size() == n, path.string(), ": key '", key, "' has ", node.size(), " entries, expected ", n);
  std::vector<double> values;
  for (const auto& v : node) {
    double value = 0;
    FSLAM_CHECK(v.IsScalar() && YAML::convert<double>::decode(v, value) && std::isfinite(value), path.string(),
                ": key '", key, "': entry ", values.size() + 1, " is not a finite number");
    values.push_back(value);
  }
  return values;
}

Rigid3d body_from_sensor(const YAML::Node& sensor, const fs::path& path) {
  const YAML::Node t_bs = sensor["T_BS"];
  FSLAM_CHECK(t_bs && t_bs.IsMap(), path.string(), ": key 'T_BS' missing or not a map with 'data'");
  const std::vector<double> m = yaml_numbers(t_bs["data"], path, "T_BS.data", 16);
  Eigen::Matrix3d r;
  r << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  return {nearest_rotation(r, path, 0), Eigen::Vector3d(m[3], m[7], m[11])};
}

}  // namespace

EurocCamera read_euroc_camera(const fs::path& yaml) {
  const YAML::Node sensor = load_opencv_yaml(yaml);
  const std::vector<double> resolution = yaml_numbers(sensor["resolution"], yaml, "resolution", 2);
  const std::vector<double> intrinsics = yaml_numbers(sensor["intrinsics"], yaml, "intrinsics", 4);
  // The undistortion maps are allocated at this size when the sequence is opened: bounded (8K UHD fits), so that a
  // bad file is an error rather than an allocation of gigabytes.
  constexpr double kMaxSide = 16384, kMaxPixels = 1 << 25;
  for (const double side : resolution) {
    FSLAM_CHECK(side >= 1 && side <= kMaxSide && side == std::floor(side), yaml.string(), ": resolution [",
                resolution[0], ", ", resolution[1], "] is not two whole numbers of pixels in [1, ", kMaxSide, "]");
  }
  FSLAM_CHECK(resolution[0] * resolution[1] <= kMaxPixels, yaml.string(), ": resolution [", resolution[0], ", ",
              resolution[1], "] has more than ", kMaxPixels, " pixels");
  EurocCamera camera;
  camera.width = static_cast<int64_t>(resolution[0]);
  camera.height = static_cast<int64_t>(resolution[1]);
  std::copy(intrinsics.begin(), intrinsics.end(), camera.intrinsics.begin());
  const YAML::Node model_node = sensor["distortion_model"];
  FSLAM_CHECK(!model_node || model_node.IsScalar(), yaml.string(), ": distortion_model is not a name");
  const std::string model = model_node ? model_node.Scalar() : "none";
  if (model == "radial-tangential" || model == "radtan") {
    const std::vector<double> d = yaml_numbers(sensor["distortion_coefficients"], yaml, "distortion_coefficients", 4);
    camera.radtan = std::array<double, 4>{d[0], d[1], d[2], d[3]};
  } else {
    FSLAM_CHECK(model == "none", yaml.string(), ": unsupported distortion_model '", model, "'");
  }
  camera.body_from_cam = body_from_sensor(sensor, yaml);
  return camera;
}

namespace {

std::string number_list(const double* values, size_t n) {
  std::string out = "[";
  for (size_t k = 0; k < n; ++k) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.17g", values[k]);
    out += (k == 0 ? "" : ", ") + std::string(text);
  }
  return out + "]";
}

}  // namespace

void write_euroc_camera(const fs::path& yaml, const EurocCamera& camera) {
  const Eigen::Matrix4d t = camera.body_from_cam.matrix();
  std::array<double, 16> row_major{};
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) row_major[static_cast<size_t>(4 * r + c)] = t(r, c);
  }
  const std::array<double, 2> resolution{static_cast<double>(camera.width), static_cast<double>(camera.height)};
  std::string text = "%YAML:1.0\n# written by fslam\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: " +
                     number_list(row_major.data(), 16) + "\nresolution: " + number_list(resolution.data(), 2) +
                     "\ncamera_model: pinhole\nintrinsics: " + number_list(camera.intrinsics.data(), 4) + "\n";
  if (camera.radtan) {
    text +=
        "distortion_model: radial-tangential\ndistortion_coefficients: " + number_list(camera.radtan->data(), 4) + "\n";
  } else {
    text += "distortion_model: none\n";
  }
  base::write_file_atomic(yaml, text);
}

std::optional<Rigid3d> read_euroc_body_from_sensor(const fs::path& yaml) {
  const YAML::Node sensor = load_opencv_yaml(yaml);
  if (!sensor["T_BS"]) return std::nullopt;
  return body_from_sensor(sensor, yaml);
}

}  // namespace fslam::base
