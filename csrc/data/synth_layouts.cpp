#include "fslam/data/synth_layouts.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "fslam/base/atomic_file.h"
#include "fslam/base/dataset_registry.h"
#include "fslam/base/euroc_sensor.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"
#include "image_utils.h"

namespace fslam::data {
namespace fs = std::filesystem;
namespace {

constexpr double kTumRate = 30;
constexpr long long kEurocPeriodNs = 50000000LL;  // 20 Hz
// First stamps, of the order of the real datasets' (TUM: Unix seconds; EuRoC: Unix nanoseconds).
constexpr double kTumStart = 1305031102.0;
constexpr long long kEurocStartNs = 1403715273000000000LL;

std::string format(const char* pattern, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), pattern, value);
  return text;
}

cv::Mat bgr_of(const at::Tensor& image) {
  cv::Mat bgr;
  cv::cvtColor(tensor_to_rgb(image), bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

// TUM's 16-bit depth: metres × 5000 (the registry's depth scale), rounded; 0 (invalid) where the depth does not fit.
cv::Mat tum_depth_of(const at::Tensor& depth) {
  const double units_per_metre = base::dataset_info(base::Dataset::kTum).depth_scale;
  const at::Tensor d = depth.contiguous();
  cv::Mat out(static_cast<int>(d.size(0)), static_cast<int>(d.size(1)), CV_16U);
  const float* z = d.data_ptr<float>();
  for (int y = 0; y < out.rows; ++y) {
    auto* row = out.ptr<uint16_t>(y);
    for (int x = 0; x < out.cols; ++x) {
      const double units = std::round(z[y * out.cols + x] * units_per_metre);
      row[x] = units >= 1 && units <= 65535 ? static_cast<uint16_t>(units) : 0;
    }
  }
  return out;
}

}  // namespace

SynthLayout synth_layout_from_name(const std::string& name) {
  if (name == "tartanair") return SynthLayout::kTartanAir;
  if (name == "tum") return SynthLayout::kTum;
  if (name == "euroc") return SynthLayout::kEuroc;
  throw Error("synth: unknown layout '" + name + "' (expected tartanair, tum or euroc)");
}

base::Rigid3d euroc_cam0_body_from_cam() {
  Eigen::Matrix3d r;
  r << 0.0148655429818, -0.999880929698, 0.00414029679422,  //
      0.999557249008, 0.0149672133247, 0.025715529948,      //
      -0.0257744366974, 0.00375618835797, 0.999660727178;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d rotation = svd.matrixU() * svd.matrixV().transpose();
  return {Eigen::Quaterniond(rotation).normalized(),
          Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949)};
}

std::vector<base::Rigid3d> write_synth_tum(const fs::path& dir, const SynthOptions& options, int64_t scene_index) {
  options.check();
  const SynthScene scene(options, scene_index);
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "depth");
  std::string rgb_list = "# color images\n# written by fslam synth --layout tum\n# timestamp filename\n";
  std::string depth_list = "# depth maps\n# written by fslam synth --layout tum\n# timestamp filename\n";
  std::vector<base::Rigid3d> poses;
  base::Trajectory world_from_cam;
  SynthReferenceCloud cloud;
  for (int64_t f = 0; f < options.frames; ++f) {
    const SynthView view = scene.render(f);
    cloud.add(f, view, scene.cam_from_world(f), options.intrinsics);
    const double stamp = kTumStart + static_cast<double>(f) / kTumRate;
    const std::string stem = format("%.6f", stamp);
    write_png_atomic(dir / "rgb" / (stem + ".png"), bgr_of(view.image));
    write_png_atomic(dir / "depth" / (stem + ".png"), tum_depth_of(view.depth));
    rgb_list += stem + " rgb/" + stem + ".png\n";
    depth_list += stem + " depth/" + stem + ".png\n";
    poses.push_back(scene.cam_from_world(f));
    world_from_cam.push_back(std::stod(stem), poses.back().inverse());
  }
  base::write_file_atomic(dir / "rgb.txt", rgb_list);
  base::write_file_atomic(dir / "depth.txt", depth_list);
  base::write_tum_trajectory(dir / "groundtruth.txt", world_from_cam);
  cloud.write(dir / base::dataset_info(base::Dataset::kTum).reference_cloud);
  const auto& k = options.intrinsics;
  base::write_file_atomic(dir / "calibration.txt", format("%.17g", k[0]) + " " + format("%.17g", k[1]) + " " +
                                                       format("%.17g", k[2]) + " " + format("%.17g", k[3]) + "\n");
  return poses;
}

std::vector<base::Rigid3d> write_synth_euroc(const fs::path& dir, const SynthOptions& options, int64_t scene_index,
                                             const base::Rigid3d& body_from_cam) {
  options.check();
  const SynthScene scene(options, scene_index);
  const fs::path cam0 = dir / "mav0" / "cam0";
  fs::create_directories(cam0 / "data");
  fs::create_directories(dir / "mav0" / "state_groundtruth_estimate0");
  std::string images = "#timestamp [ns],filename\n";
  std::vector<base::Rigid3d> poses;
  base::Trajectory world_from_body;
  const base::Rigid3d cam_from_body = body_from_cam.inverse();
  for (int64_t f = 0; f < options.frames; ++f) {
    const SynthView view = scene.render(f);
    const long long ns = kEurocStartNs + f * kEurocPeriodNs;
    const std::string name = std::to_string(ns) + ".png";
    cv::Mat gray;
    cv::cvtColor(tensor_to_rgb(view.image), gray, cv::COLOR_RGB2GRAY);
    write_png_atomic(cam0 / "data" / name, gray);
    images += std::to_string(ns) + "," + name + "\n";
    poses.push_back(scene.cam_from_world(f));
    // T_WB = T_WC · T_BS⁻¹ (the reader and fslam evaluate take T_WC = T_WB · T_BS).
    world_from_body.push_back(static_cast<double>(ns) * 1e-9, poses.back().inverse() * cam_from_body);
  }
  base::write_file_atomic(cam0 / "data.csv", images);
  base::EurocCamera camera;
  camera.width = options.width;
  camera.height = options.height;
  camera.intrinsics = options.intrinsics;
  camera.body_from_cam = body_from_cam;
  base::write_euroc_camera(cam0 / "sensor.yaml", camera);
  base::write_euroc_trajectory(dir / "mav0" / "state_groundtruth_estimate0" / "data.csv", world_from_body);
  return poses;
}

std::vector<fs::path> write_synth_sequences(const fs::path& output, const SynthOptions& options, int64_t scenes,
                                            SynthLayout layout) {
  if (layout == SynthLayout::kTartanAir) return write_synth_dataset(output, options, scenes);
  const base::DatasetInfo& dataset =
      base::dataset_info(layout == SynthLayout::kTum ? base::Dataset::kTum : base::Dataset::kEuroc);
  FSLAM_CHECK(scenes >= 1 && scenes <= static_cast<int64_t>(dataset.sequences.size()), "synth: --layout ", dataset.name,
              " names its scenes after the ", dataset.sequences.size(), " evaluation sequences of ", dataset.title,
              ": scenes must be in [1, ", dataset.sequences.size(), "], got ", scenes);
  std::vector<fs::path> dirs;
  for (int64_t i = 0; i < scenes; ++i) {
    const fs::path dir = output / dataset.sequences[static_cast<size_t>(i)].directory;
    if (layout == SynthLayout::kTum) {
      write_synth_tum(dir, options, i);
    } else {
      write_synth_euroc(dir, options, i);
    }
    dirs.push_back(dir);
  }
  return dirs;
}

}  // namespace fslam::data
