#include "image_utils.h"

#include <ATen/ATen.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "fslam/base/atomic_file.h"
#include "fslam/io/npy.h"
#include "fslam/util/check.h"

namespace fslam::data {
namespace fs = std::filesystem;

namespace {
void check_size(const cv::Mat& image, const fs::path& path, int64_t width, int64_t height) {
  if (width <= 0 || height <= 0) return;
  FSLAM_CHECK(image.cols == width && image.rows == height, path.string(), ": image is ", image.cols, "x", image.rows,
              ", the sequence's camera is ", width, "x", height);
}
}  // namespace

cv::Mat load_color_image(const fs::path& path, int64_t width, int64_t height) {
  FSLAM_CHECK(fs::is_regular_file(path), path.string(), ": image file missing");
  cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  FSLAM_CHECK(!raw.empty(), path.string(), ": cannot decode image");
  if (raw.depth() == CV_16U) raw.convertTo(raw, CV_8U, 1.0 / 257.0);
  FSLAM_CHECK(raw.depth() == CV_8U, path.string(), ": unsupported image depth (need 8 or 16 bit)");
  check_size(raw, path, width, height);
  cv::Mat rgb;
  switch (raw.channels()) {
    case 1:
      cv::cvtColor(raw, rgb, cv::COLOR_GRAY2RGB);
      break;
    case 3:
      cv::cvtColor(raw, rgb, cv::COLOR_BGR2RGB);
      break;
    case 4:
      cv::cvtColor(raw, rgb, cv::COLOR_BGRA2RGB);
      break;
    default:
      throw Error(detail::concat(path.string(), ": unsupported channel count ", raw.channels()));
  }
  return rgb;
}

cv::Mat load_depth_metres(const FrameRecord& record, int64_t width, int64_t height) {
  const fs::path& path = record.depth;
  FSLAM_CHECK(fs::is_regular_file(path), path.string(), ": depth file missing");
  cv::Mat depth;
  if (path.extension() == ".npy") {
    at::Tensor t = io::read_npy(path);
    FSLAM_CHECK(t.dim() == 2, path.string(), ": depth .npy must be 2-D, got shape ", t.sizes());
    t = t.to(at::kFloat).contiguous();
    depth = cv::Mat(static_cast<int>(t.size(0)), static_cast<int>(t.size(1)), CV_32F, t.data_ptr<float>()).clone();
  } else {
    cv::Mat raw = cv::imread(path.string(), cv::IMREAD_ANYDEPTH);
    FSLAM_CHECK(!raw.empty(), path.string(), ": cannot decode depth image");
    FSLAM_CHECK(raw.channels() == 1, path.string(), ": depth image must have one channel");
    raw.convertTo(depth, CV_32F);
  }
  check_size(depth, path, width, height);
  const float invalid = record.depth_invalid_value ? static_cast<float>(*record.depth_invalid_value) : NAN;
  const float scale = static_cast<float>(1.0 / record.depth_scale);
  for (int y = 0; y < depth.rows; ++y) {
    float* row = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      const float v = row[x];
      row[x] = (!std::isfinite(v) || v <= 0 || v == invalid) ? 0.f : v * scale;
    }
  }
  return depth;
}

cv::Mat UndistortMaps::apply(const cv::Mat& image, int interpolation) const {
  cv::Mat out;
  cv::remap(image, out, map_x, map_y, interpolation, cv::BORDER_CONSTANT);
  return out;
}

UndistortMaps make_undistort_maps(const Camera& camera, const PinholeTarget& target) {
  // For every pixel of the pinhole output, where the distorted raw image saw that ray (OpenCV's radial-tangential
  // model: x_d = x·(1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²), y likewise with p1 and p2 swapped). The
  // output pixel's ray is Rᵀ·K'⁻¹·(u, v, 1) in the raw camera. Written here because cv::initUndistortRectifyMap
  // lives in calib3d, which the project does not link.
  const auto& k = camera.intrinsics;
  const auto& d = camera.distortion;
  const auto& kt = target.intrinsics;
  const auto& r = target.rotation;
  UndistortMaps maps;
  const int w = static_cast<int>(camera.width), h = static_cast<int>(camera.height);
  maps.map_x.create(h, w, CV_32FC1);
  maps.map_y.create(h, w, CV_32FC1);
  for (int v = 0; v < h; ++v) {
    float* mx = maps.map_x.ptr<float>(v);
    float* my = maps.map_y.ptr<float>(v);
    const double yt = (v - kt[3]) / kt[1];
    for (int u = 0; u < w; ++u) {
      const double xt = (u - kt[2]) / kt[0];
      const double rx = r[0] * xt + r[3] * yt + r[6], ry = r[1] * xt + r[4] * yt + r[7],
                   rz = r[2] * xt + r[5] * yt + r[8];
      if (rz <= 0) {  // behind the raw camera: nothing to sample
        mx[u] = my[u] = -1.f;
        continue;
      }
      const double x = rx / rz, y = ry / rz;
      const double r2 = x * x + y * y;
      const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
      const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
      const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
      mx[u] = static_cast<float>(k[0] * xd + k[2]);
      my[u] = static_cast<float>(k[1] * yd + k[3]);
    }
  }
  return maps;
}

cv::Mat apply_resize_crop(const cv::Mat& image, const ResizeCrop& rc, int interpolation) {
  cv::Mat resized = image;
  if (rc.resized_width != image.cols || rc.resized_height != image.rows) {
    // INTER_NEAREST maps x_dst to floor(x_dst / s), half a pixel off the centre convention; _EXACT does not.
    int method = interpolation == cv::INTER_NEAREST ? cv::INTER_NEAREST_EXACT : interpolation;
    if (method != cv::INTER_NEAREST_EXACT) {
      method = (rc.resized_width < image.cols && rc.resized_height < image.rows) ? cv::INTER_AREA : cv::INTER_LINEAR;
    }
    cv::resize(image, resized, cv::Size(static_cast<int>(rc.resized_width), static_cast<int>(rc.resized_height)), 0, 0,
               method);
  }
  return resized(cv::Rect(static_cast<int>(rc.x0), static_cast<int>(rc.y0), static_cast<int>(rc.width),
                          static_cast<int>(rc.height)))
      .clone();
}

at::Tensor rgb_to_tensor(const cv::Mat& rgb) {
  FSLAM_CHECK(rgb.type() == CV_8UC3, "rgb_to_tensor: need CV_8UC3");
  cv::Mat c = rgb.isContinuous() ? rgb : rgb.clone();
  return at::from_blob(c.data, {c.rows, c.cols, 3}, at::kByte).permute({2, 0, 1}).contiguous();
}

at::Tensor depth_to_tensor(const cv::Mat& depth) {
  FSLAM_CHECK(depth.type() == CV_32FC1, "depth_to_tensor: need CV_32FC1");
  cv::Mat c = depth.isContinuous() ? depth : depth.clone();
  return at::from_blob(c.data, {c.rows, c.cols}, at::kFloat).clone();
}

cv::Mat tensor_to_rgb(const at::Tensor& image) {
  FSLAM_CHECK(image.dim() == 3 && image.size(0) == 3 && image.scalar_type() == at::kByte,
              "tensor_to_rgb: need [3, H, W] uint8, got ", image.sizes(), " ", image.scalar_type());
  const at::Tensor hwc = image.permute({1, 2, 0}).contiguous().cpu();
  cv::Mat view(static_cast<int>(hwc.size(0)), static_cast<int>(hwc.size(1)), CV_8UC3, hwc.data_ptr());
  return view.clone();
}

void write_png_atomic(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> png;
  FSLAM_CHECK(cv::imencode(".png", image, png, {cv::IMWRITE_PNG_COMPRESSION, 1}), path.string(),
              ": PNG encoding failed");
  base::write_file_atomic(path, std::string(png.begin(), png.end()));
}

}  // namespace fslam::data
