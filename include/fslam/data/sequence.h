// Image sequences for inference and evaluation: a list of frame records read lazily (streaming, nothing preloaded),
// undistorted to a pinhole camera where the dataset is distorted, and resized/cropped to a working resolution.
//
// Working-resolution transform (ReaderOptions::height/width). With cv::resize's half-pixel convention, a pixel
// x of the source lands at x' = (x + 0.5)·s − 0.5 after scaling by s, and at x' − x0 after cropping x0 columns.
// Hence fx' = s·fx and cx' = (cx + 0.5)·s − 0.5 − x0 (likewise y). kCover scales by one factor so the image covers
// the target and centre-crops the excess; kStretch scales x and y independently to exactly the target; kArea
// (DROID-SLAM's test_eth3d.py) scales both sides by √(target area / native area), keeping the aspect ratio and the
// field of view, truncates the scaled size to whole pixels and crops the bottom and right down to multiples of 8.
// A border crop (crop_x, crop_y: DROID-SLAM's test_tum.py removes the undistortion's black border) is taken from
// every side after the kCover/kStretch resize, which then targets the size plus both borders. Without a target size
// the native image is centre-cropped down to multiples of 8.
//
// Undistortion (cameras with distortion, or with undistort_to set): every output pixel is the raw image's sample
// where the pinhole camera `undistort_to` (default: the native intrinsics), rotated by `rectification` (OpenCV's R,
// camera → rectified camera; default identity), sees its ray: cv::initUndistortRectifyMap's rule. The working
// intrinsics are then those of that pinhole camera, resized and cropped.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fslam/base/rigid3.h"
#include "fslam/data/frame.h"

namespace fslam::util {
template <typename Options>
class OptionTable;
}  // namespace fslam::util

namespace fslam::data {

enum class ResizeMode { kCover, kStretch, kArea };

struct ReaderOptions {
  int64_t height = 0;  // working height (multiple of 8); 0 with width 0: native size cropped to /8
  int64_t width = 0;   // working width (multiple of 8)
  ResizeMode resize = ResizeMode::kCover;
  int64_t crop_x = 0, crop_y = 0;  // working-resolution pixels removed at each side after the resize (≥ 0)
  std::optional<std::array<double, 4>> undistort_to;   // pinhole fx, fy, cx, cy (native pixels) to undistort to
  std::optional<std::array<double, 9>> rectification;  // row-major rotation, camera → rectified camera
  int64_t stride = 1;                                  // every stride-th image of the dataset's list (≥ 1)
  int64_t start = 0;                                   // first image of the list (≥ 0)
  int64_t max_frames = -1;                             // at most this many frames (−1: all)
  bool load_depth = false;                             // read ground-truth depth where the dataset has it
  double max_time_diff = 0.02;  // seconds: association tolerance of depth/pose stamps to image stamps (TUM, ETH3D)
  double fps = 30.0;            // timestamps = index / fps for datasets without stamps (image folder, 7-Scenes)
  void check() const;           // throws fslam::Error naming the bad field (reader_options_table)
};

// The option table of ReaderOptions (util/option_table.h): keys named as the fields. `load_depth` is set by a
// command from its flow source rather than by a config.
const util::OptionTable<ReaderOptions>& reader_options_table();

// Pinhole intrinsics (fx, fy, cx, cy) plus optional radial-tangential distortion (k1, k2, p1, p2, k3).
struct Camera {
  int64_t width = 0, height = 0;  // native image size
  std::array<double, 4> intrinsics{};
  std::array<double, 5> distortion{};  // all zero: no undistortion
  bool distorted() const;
};

// The pinhole camera a reader's images are remapped to (see the header comment), and whether a remap is needed.
struct PinholeTarget {
  std::array<double, 4> intrinsics{};  // native pixels
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  bool remap = false;
};
PinholeTarget pinhole_target(const Camera& camera, const ReaderOptions& options);

// One image of a dataset's list.
struct FrameRecord {
  std::filesystem::path image;
  double timestamp = 0;
  std::optional<base::Rigid3d> cam_from_world;  // the ground truth, when the dataset has a pose for it
  std::filesystem::path depth;                  // "" when none
  double depth_scale = 1.0;  // stored value / depth_scale = metres (PNG: 5000 TUM, 1000 7-Scenes; .npy: 1)
  // Depth values to treat as invalid (besides 0, NaN, Inf): e.g. 65535 in 7-Scenes.
  std::optional<double> depth_invalid_value;
};

// A sequence of frames read on demand.
class Sequence {
 public:
  virtual ~Sequence() = default;
  virtual int64_t size() const = 0;
  // Frame `index` ∈ [0, size()). Throws fslam::Error (naming the file) on a missing or unreadable image, or one whose
  // size differs from the sequence's camera.
  virtual Frame read(int64_t index) = 0;
  virtual std::string name() const = 0;
  // Intrinsics [fx, fy, cx, cy] at the working resolution, and the working size.
  virtual std::array<double, 4> intrinsics() const = 0;
  virtual int64_t height() const = 0;
  virtual int64_t width() const = 0;
};

// The sequence of image files most readers produce: records are selected by start/stride/max_frames; an empty
// selection is an error naming the dataset.
std::unique_ptr<Sequence> make_file_sequence(std::string name, Camera camera, std::vector<FrameRecord> records,
                                             const ReaderOptions& options);

// The working-resolution transform of a camera (see the header comment): scale sx, sy, then crop (x0, y0).
struct ResizeCrop {
  double sx = 1, sy = 1;
  int64_t resized_width = 0, resized_height = 0;
  int64_t x0 = 0, y0 = 0;
  int64_t width = 0, height = 0;  // final size
  std::array<double, 4> apply(const std::array<double, 4>& intrinsics) const;
};
ResizeCrop make_resize_crop(int64_t native_width, int64_t native_height, const ReaderOptions& options);

}  // namespace fslam::data
