#include "fslam/io/depth_image.h"

#include <ATen/ATen.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "fslam/base/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::io {

at::Tensor colorize_inverse_depth(const at::Tensor& disps, const DepthColorOptions& options) {
  FSLAM_CHECK(disps.defined() && disps.dim() == 2 && disps.is_floating_point(),
              "colorize_inverse_depth: disps must be a floating-point [h, w] tensor");
  FSLAM_CHECK(
      options.low_percentile >= 0 && options.low_percentile < options.high_percentile && options.high_percentile <= 100,
      "colorize_inverse_depth: percentiles must satisfy 0 <= low < high <= 100, got ", options.low_percentile, " and ",
      options.high_percentile);
  const at::Tensor d = disps.detach().to(at::kCPU, at::kFloat).contiguous();
  const at::Tensor finite = at::isfinite(d);
  const at::Tensor values = d.masked_select(finite);
  // Levels 0..255 of the colour map; a constant (or empty) map takes the middle.
  at::Tensor level = at::full_like(d, 127.5);
  if (values.numel() > 0) {
    const at::Tensor range =
        at::quantile(values, at::tensor({options.low_percentile / 100, options.high_percentile / 100}, at::kFloat));
    const float low = range[0].item<float>(), high = range[1].item<float>();
    if (high > low) level = ((d - low) / (high - low)).clamp(0, 1) * 255;
  }
  at::Tensor gray = level.round().to(at::kByte).contiguous();
  const cv::Mat gray_mat(static_cast<int>(d.size(0)), static_cast<int>(d.size(1)), CV_8UC1, gray.data_ptr());
  cv::Mat bgr;
  cv::applyColorMap(gray_mat, bgr, cv::COLORMAP_INFERNO);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  at::Tensor image = at::from_blob(rgb.data, {d.size(0), d.size(1), 3}, at::kByte).clone();
  image.masked_fill_(at::logical_not(finite).unsqueeze(-1), 0);
  return image;
}

void write_inverse_depth_png(const std::filesystem::path& path, const at::Tensor& disps,
                             const DepthColorOptions& options) {
  const at::Tensor rgb = colorize_inverse_depth(disps, options);
  const cv::Mat rgb_mat(static_cast<int>(rgb.size(0)), static_cast<int>(rgb.size(1)), CV_8UC3, rgb.data_ptr());
  cv::Mat bgr;
  cv::cvtColor(rgb_mat, bgr, cv::COLOR_RGB2BGR);
  std::vector<uchar> buffer;
  FSLAM_CHECK(cv::imencode(".png", bgr, buffer), "cannot encode the depth image ", path.string(), " as PNG");
  base::write_file_atomic(path, std::string(buffer.begin(), buffer.end()));
}

}  // namespace fslam::io
