#include "fslam/data/sequence.h"

#include <ATen/ATen.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "fslam/io/npy.h"
#include "fslam/util/check.h"
#include "fslam/util/option_table.h"
#include "image_utils.h"

namespace fslam::data {

namespace {

// "" when `r` (row-major) is a rotation to 1e-6: R·Rᵀ = I and det R = 1.
bool is_rotation(const std::array<double, 9>& r) {
  double worst = 0;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      double dot = 0;
      for (int c = 0; c < 3; ++c) dot += r[3 * a + c] * r[3 * b + c];
      worst = std::max(worst, std::abs(dot - (a == b ? 1.0 : 0.0)));
    }
  }
  const double det =
      r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) + r[2] * (r[3] * r[7] - r[4] * r[6]);
  return worst < 1e-6 && std::abs(det - 1) < 1e-6;
}

std::string size_rule(const ReaderOptions& o, const util::OptionTable<ReaderOptions>::KeyOf& key) {
  if ((o.height == 0) != (o.width == 0))
    return key("height") + " and " + key("width") + " must both be 0 or both set, got " + std::to_string(o.height) +
           "x" + std::to_string(o.width);
  if (o.height % 8 != 0 || o.width % 8 != 0)
    return "the working size " + key("height") + " x " + key("width") +
           " must be a multiple of 8 in each dimension, got " + std::to_string(o.height) + "x" +
           std::to_string(o.width);
  return "";
}

std::string crop_rule(const ReaderOptions& o, const util::OptionTable<ReaderOptions>::KeyOf& key) {
  if ((o.crop_x != 0 || o.crop_y != 0) && o.height == 0)
    return "a border crop (" + key("crop_y") + ", " + key("crop_x") + ") needs a working size (" + key("height") + ")";
  if (o.resize == ResizeMode::kArea && (o.crop_x != 0 || o.crop_y != 0 || o.height == 0))
    return key("resize") + " area takes a target size (its area) and no border crop";
  return "";
}

std::string camera_rule(const ReaderOptions& o, const util::OptionTable<ReaderOptions>::KeyOf& key) {
  if (o.undistort_to) {
    const auto& k = *o.undistort_to;
    // `> 0` alone lets an infinite focal length through.
    if (!(std::isfinite(k[0]) && std::isfinite(k[1]) && std::isfinite(k[2]) && std::isfinite(k[3]) && k[0] > 0 &&
          k[1] > 0))
      return key("undistort_to") + " needs finite fx, fy > 0 and finite cx, cy, got " +
             util::option_text(o.undistort_to);
  }
  if (o.rectification && !is_rotation(*o.rectification))
    return key("rectification") + " must be a rotation matrix (orthonormal, det 1)";
  return "";
}

}  // namespace

const util::OptionTable<ReaderOptions>& reader_options_table() {
  static const util::OptionTable<ReaderOptions> table = [] {
    using util::at_least;
    using util::greater_than;
    util::OptionTable<ReaderOptions> t;
    t.add("height", &ReaderOptions::height, "working resolution (multiples of 8; 0 with width 0: native size)",
          at_least(0))
        .add("width", &ReaderOptions::width, "", at_least(0))
        .add_enum("resize", &ReaderOptions::resize,
                  {{"cover", ResizeMode::kCover}, {"stretch", ResizeMode::kStretch}, {"area", ResizeMode::kArea}},
                  "cover (scale, centre-crop) | stretch | area (keep aspect ratio and area)")
        .add("crop_y", &ReaderOptions::crop_y, "rows removed at the top and bottom after the resize", at_least(0))
        .add("crop_x", &ReaderOptions::crop_x, "columns removed at the left and right", at_least(0))
        .add("undistort_to", &ReaderOptions::undistort_to,
             "[fx, fy, cx, cy] native px: the pinhole camera to undistort to ([] = the native one)")
        .add("rectification", &ReaderOptions::rectification,
             "row-major rotation camera -> rectified camera ([] = identity)")
        .add("stride", &ReaderOptions::stride, "every stride-th image", at_least(1))
        .add("start", &ReaderOptions::start, "first image", at_least(0))
        .add("max_frames", &ReaderOptions::max_frames, "at most this many frames (-1: all)", at_least(-1))
        .add("load_depth", &ReaderOptions::load_depth, "read ground-truth depth where the dataset has it")
        .add("max_time_diff", &ReaderOptions::max_time_diff, "s: depth/pose stamps associated to image stamps",
             greater_than(0.0))
        .add("fps", &ReaderOptions::fps, "timestamps index / fps for datasets without stamps", greater_than(0.0))
        .add_rule([](const ReaderOptions& o, const auto& key) {
          return o.max_frames == 0 ? key("max_frames") + " must be -1 (all) or > 0, got 0" : std::string();
        })
        .add_rule(size_rule)
        .add_rule(crop_rule)
        .add_rule(camera_rule);
    return t;
  }();
  return table;
}

void ReaderOptions::check() const {
  reader_options_table().check(*this, "ReaderOptions");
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
