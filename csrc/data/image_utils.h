// Private helpers of the data layer: OpenCV images ↔ tensors, undistortion maps, the working-resolution transform.
#pragma once

#include <ATen/core/Tensor.h>

#include <filesystem>
#include <opencv2/core.hpp>

#include "fslam/data/sequence.h"

namespace fslam::data {

// Reads an 8-bit colour or gray image as 3-channel RGB. Errors name the file: missing, unreadable, or (when
// width/height > 0) of another size than expected.
cv::Mat load_color_image(const std::filesystem::path& path, int64_t width, int64_t height);

// Reads a depth map in metres (CV_32F): 16-bit PNG / scale, or a float .npy; 0 where invalid (0, NaN, Inf,
// record.depth_invalid_value). Errors name the file as load_color_image.
cv::Mat load_depth_metres(const FrameRecord& record, int64_t width, int64_t height);

// Remap tables from the raw distorted image to the pinhole camera `target` (native size).
struct UndistortMaps {
  cv::Mat map_x, map_y;
  cv::Mat apply(const cv::Mat& image, int interpolation) const;
};
UndistortMaps make_undistort_maps(const Camera& camera, const PinholeTarget& target);

// Resizes (cv::resize: area when shrinking, bilinear when enlarging, or `interpolation` when it is INTER_NEAREST)
// and crops as `rc` says.
cv::Mat apply_resize_crop(const cv::Mat& image, const ResizeCrop& rc, int interpolation);

// RGB CV_8UC3 [H, W] → [3, H, W] uint8 tensor (copied); CV_32F [H, W] → [H, W] float32 tensor (copied).
at::Tensor rgb_to_tensor(const cv::Mat& rgb);
at::Tensor depth_to_tensor(const cv::Mat& depth);
// [3, H, W] uint8 tensor → RGB CV_8UC3 (copied).
cv::Mat tensor_to_rgb(const at::Tensor& image);

// Writes `image` (8-bit gray or BGR, or 16-bit gray) as a PNG, atomically (fast compression: generated data).
void write_png_atomic(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace fslam::data
