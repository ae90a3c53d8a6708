#include "fslam/data/sequence.h"

#include <ATen/ATen.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "fslam/io/npy.h"
#include "fslam/util/check.h"
#include "image_utils.h"

namespace fslam::data {

void ReaderOptions::check() const {
  FSLAM_CHECK((height == 0) == (width == 0), "ReaderOptions: height and width must both be 0 or both set, got ", height,
              "x", width);
  FSLAM_CHECK(height >= 0 && height % 8 == 0 && width % 8 == 0, "ReaderOptions: working size ", height, "x", width,
              " must be a positive multiple of 8");
  FSLAM_CHECK(stride >= 1, "ReaderOptions: stride must be >= 1, got ", stride);
  FSLAM_CHECK(start >= 0, "ReaderOptions: start must be >= 0, got ", start);
  FSLAM_CHECK(max_frames == -1 || max_frames > 0, "ReaderOptions: max_frames must be -1 or > 0, got ", max_frames);
  FSLAM_CHECK(max_time_diff > 0, "ReaderOptions: max_time_diff must be > 0, got ", max_time_diff);
  FSLAM_CHECK(fps > 0, "ReaderOptions: fps must be > 0, got ", fps);
  FSLAM_CHECK(crop_x >= 0 && crop_y >= 0, "ReaderOptions: crop must be >= 0, got ", crop_y, ", ", crop_x);
  FSLAM_CHECK((crop_x == 0 && crop_y == 0) || height > 0, "ReaderOptions: a border crop needs a working size");
  FSLAM_CHECK(resize != ResizeMode::kArea || (crop_x == 0 && crop_y == 0 && height > 0),
              "ReaderOptions: resize area takes a target size (its area) and no border crop");
  if (undistort_to) {
    const auto& k = *undistort_to;
    // `> 0` alone lets an infinite focal length through.
    FSLAM_CHECK(std::isfinite(k[0]) && std::isfinite(k[1]) && std::isfinite(k[2]) && std::isfinite(k[3]) && k[0] > 0 &&
                    k[1] > 0,
                "ReaderOptions: undistort_to (input.undistort_to) needs finite fx, fy > 0 and finite cx, cy, got [",
                k[0], ", ", k[1], ", ", k[2], ", ", k[3], "]");
  }
  if (rectification) {
    const auto& r = *rectification;
    double worst = 0;  // R·Rᵀ = I and det R = 1 to 1e-6
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        double dot = 0;
        for (int c = 0; c < 3; ++c) dot += r[3 * a + c] * r[3 * b + c];
        worst = std::max(worst, std::abs(dot - (a == b ? 1.0 : 0.0)));
      }
    }
    const double det =
        r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) + r[2] * (r[3] * r[7] - r[4] * r[6]);
    FSLAM_CHECK(worst < 1e-6 && std::abs(det - 1) < 1e-6,
                "ReaderOptions: rectification must be a rotation matrix (orthonormal, det 1)");
  }
}

PinholeTarget pinhole_target(const Camera& camera, const ReaderOptions& options) {
  PinholeTarget t;
  t.intrinsics = options.undistort_to.value_or(camera.intrinsics);
  if (options.rectification) t.rotation = *options.rectification;
  t.remap = camera.distorted() || options.undistort_to.has_value() || options.rectification.has_value();
  return t;
}

bool Camera::distorted() const {
  for (double d : distortion) {
    if (d != 0) return true;
  }
  return false;
}

std::array<double, 4> ResizeCrop::apply(const std::array<double, 4>& k) const {
  return {k[0] * sx, k[1] * sy, (k[2] + 0.5) * sx - 0.5 - static_cast<double>(x0),
          (k[3] + 0.5) * sy - 0.5 - static_cast<double>(y0)};
}

ResizeCrop make_resize_crop(int64_t native_width, int64_t native_height, const ReaderOptions& options) {
  FSLAM_CHECK(native_width >= 8 && native_height >= 8, "image of ", native_width, "x", native_height,
              " is smaller than 8x8");
  ResizeCrop rc;
  const int64_t target_width = options.width + 2 * options.crop_x;
  const int64_t target_height = options.height + 2 * options.crop_y;
  if (options.width == 0) {
    rc.resized_width = native_width;
    rc.resized_height = native_height;
    rc.width = native_width / 8 * 8;
    rc.height = native_height / 8 * 8;
  } else if (options.resize == ResizeMode::kArea) {
    // test_eth3d.py: h1 = int(h0·√(A / (h0·w0))), likewise w1, then image[:h1 − h1 % 8, :w1 − w1 % 8].
    const double s = std::sqrt(static_cast<double>(options.height * options.width) /
                               static_cast<double>(native_height * native_width));
    rc.resized_width = static_cast<int64_t>(native_width * s);
    rc.resized_height = static_cast<int64_t>(native_height * s);
    FSLAM_CHECK(rc.resized_width >= 8 && rc.resized_height >= 8, "resize area: ", native_width, "x", native_height,
                " scaled to ", rc.resized_width, "x", rc.resized_height, " is smaller than 8x8");
    rc.sx = static_cast<double>(rc.resized_width) / native_width;
    rc.sy = static_cast<double>(rc.resized_height) / native_height;
    rc.width = rc.resized_width / 8 * 8;
    rc.height = rc.resized_height / 8 * 8;
    return rc;  // the crop keeps the top-left corner
  } else if (options.resize == ResizeMode::kStretch) {
    rc.sx = static_cast<double>(target_width) / native_width;
    rc.sy = static_cast<double>(target_height) / native_height;
    rc.resized_width = target_width;
    rc.resized_height = target_height;
    rc.width = options.width;
    rc.height = options.height;
  } else {
    const double s =
        std::max(static_cast<double>(target_width) / native_width, static_cast<double>(target_height) / native_height);
    rc.resized_width = std::max<int64_t>(target_width, std::llround(native_width * s));
    rc.resized_height = std::max<int64_t>(target_height, std::llround(native_height * s));
    // The scale cv::resize actually applies to each axis.
    rc.sx = static_cast<double>(rc.resized_width) / native_width;
    rc.sy = static_cast<double>(rc.resized_height) / native_height;
    rc.width = options.width;
    rc.height = options.height;
  }
  rc.x0 = (rc.resized_width - rc.width) / 2;
  rc.y0 = (rc.resized_height - rc.height) / 2;
  return rc;
}

namespace {

class FileSequence final : public Sequence {
 public:
  FileSequence(std::string name, Camera camera, std::vector<FrameRecord> records, const ReaderOptions& options)
      : name_(std::move(name)), camera_(camera), options_(options) {
    options.check();
    FSLAM_CHECK(!records.empty(), name_, ": the sequence has no images");
    for (size_t i = static_cast<size_t>(options.start); i < records.size(); i += static_cast<size_t>(options.stride)) {
      if (options.max_frames > 0 && static_cast<int64_t>(records_.size()) >= options.max_frames) break;
      records_.push_back(std::move(records[i]));
      source_index_.push_back(static_cast<int64_t>(i));
    }
    FSLAM_CHECK(!records_.empty(), name_, ": no images left after start=", options.start, " stride=", options.stride,
                " (", records.size(), " in the list)");
    FSLAM_CHECK(camera_.width > 0 && camera_.height > 0, name_, ": camera size unknown");
    resize_ = make_resize_crop(camera_.width, camera_.height, options_);
    pinhole_ = pinhole_target(camera_, options_);
    if (pinhole_.remap) undistort_ = make_undistort_maps(camera_, pinhole_);
  }

  int64_t size() const override { return static_cast<int64_t>(records_.size()); }
  std::string name() const override { return name_; }
  std::array<double, 4> intrinsics() const override { return resize_.apply(pinhole_.intrinsics); }
  int64_t height() const override { return resize_.height; }
  int64_t width() const override { return resize_.width; }

  Frame read(int64_t index) override {
    FSLAM_CHECK(index >= 0 && index < size(), name_, ": frame index ", index, " out of range [0, ", size(), ")");
    const FrameRecord& record = records_[static_cast<size_t>(index)];
    Frame frame;
    frame.index = index;
    frame.source_index = source_index_[static_cast<size_t>(index)];
    frame.timestamp = record.timestamp;
    frame.image_path = record.image.string();
    cv::Mat image = load_color_image(record.image, camera_.width, camera_.height);
    if (undistort_) image = undistort_->apply(image, cv::INTER_LINEAR);
    frame.image = rgb_to_tensor(apply_resize_crop(image, resize_, cv::INTER_AREA));
    const auto k = intrinsics();
    frame.intrinsics = at::tensor(std::vector<double>(k.begin(), k.end()), at::kDouble);
    if (record.cam_from_world) {
      const std::array<double, 7> p = record.cam_from_world->to_array();  // the core's [7] layout
      frame.cam_from_world = at::tensor(std::vector<double>(p.begin(), p.end()), at::kDouble);
    }
    if (options_.load_depth && !record.depth.empty()) {
      cv::Mat depth = load_depth_metres(record, camera_.width, camera_.height);
      if (undistort_) depth = undistort_->apply(depth, cv::INTER_NEAREST);
      frame.depth = depth_to_tensor(apply_resize_crop(depth, resize_, cv::INTER_NEAREST));
    }
    return frame;
  }

 private:
  std::string name_;
  Camera camera_;
  ReaderOptions options_;
  std::vector<FrameRecord> records_;
  std::vector<int64_t> source_index_;
  ResizeCrop resize_;
  PinholeTarget pinhole_;
  std::optional<UndistortMaps> undistort_;
};

}  // namespace

std::unique_ptr<Sequence> make_file_sequence(std::string name, Camera camera, std::vector<FrameRecord> records,
                                             const ReaderOptions& options) {
  return std::make_unique<FileSequence>(std::move(name), camera, std::move(records), options);
}

}  // namespace fslam::data
