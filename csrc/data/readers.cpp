#include "fslam/data/readers.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <regex>
#include <sstream>

#include "fslam/base/dataset_registry.h"
#include "fslam/base/euroc_sensor.h"
#include "fslam/base/text_table.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"
#include "image_utils.h"

namespace fslam::data {
namespace fs = std::filesystem;
using base::TableRow;

namespace {

bool is_number(const std::string& text) {
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  return !text.empty() && end != text.c_str() && *end == '\0';
}

// A column-title row without '#' ("timestamp filename") before the data: its first field is not a number.
bool is_header(const TableRow& row) {
  return !is_number(row.fields[0]);
}

struct Stamped {
  double stamp;
  std::string value;  // a path
};

// Rows "stamp path" of a TUM-style list (rgb.txt, depth.txt).
std::vector<Stamped> read_stamped_list(const fs::path& path) {
  std::vector<Stamped> list;
  for (const TableRow& row : base::read_table(path, 2)) {
    if (list.empty() && is_header(row)) continue;
    list.push_back({base::parse_number(path, row, 0), row.fields[1]});
  }
  return list;
}

// A ground-truth trajectory as `fslam evaluate` reads it (the TUM tools' tolerant rules); stamps in seconds as the
// image lists have them.
base::Trajectory read_ground_truth(const fs::path& path) {
  return base::read_tum_trajectory(path, /*strict=*/false, base::StampUnit::kSeconds);
}

// Index of the element of sorted `stamps` nearest to t, or -1 when farther than tol.
template <typename T, typename Get>
int64_t nearest(const std::vector<T>& items, Get get, double t, double tol) {
  auto it = std::lower_bound(items.begin(), items.end(), t, [&](const T& a, double v) { return get(a) < v; });
  int64_t best = -1;
  double best_diff = tol;
  for (auto c : {it, it == items.begin() ? it : it - 1}) {
    if (c == items.end()) continue;
    const double diff = std::abs(get(*c) - t);
    if (diff <= best_diff) {
      best_diff = diff;
      best = c - items.begin();
    }
  }
  return best;
}

template <typename T, typename Get>
void sort_by(std::vector<T>& items, Get get) {
  std::stable_sort(items.begin(), items.end(), [&](const T& a, const T& b) { return get(a) < get(b); });
}

cv::Size image_size(const fs::path& path) {
  FSLAM_CHECK(fs::is_regular_file(path), path.string(), ": image file missing");
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  FSLAM_CHECK(!image.empty(), path.string(), ": cannot decode image");
  return image.size();
}

// "Camera.fx: 535.4" style keys of an ORB-SLAM yaml; empty when the file has no Camera.fx.
std::map<std::string, double> read_orbslam_yaml(const fs::path& path) {
  std::ifstream in(path);
  std::map<std::string, double> values;
  std::string line;
  const std::regex pattern(R"(^\s*Camera\.(\w+)\s*:\s*([-+0-9.eE]+))");
  for (int number = 1; std::getline(in, line); ++number) {
    std::smatch m;
    if (!std::regex_search(line, m, pattern)) continue;
    const std::string text = m[2];
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    FSLAM_CHECK(end != text.c_str() && std::isfinite(value), path.string(), ":", number, ": Camera.", m[1].str(),
                " is not a finite number: '", text, "'");
    values[m[1]] = value;
  }
  return values;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// TUM's published calibration of the Kinects (fr1, fr2, fr3), chosen from the sequence name.
std::optional<Camera> tum_published_camera(const std::string& name) {
  Camera c;
  c.width = 640;
  c.height = 480;
  if (contains(name, "freiburg1") || contains(name, "fr1")) {
    c.intrinsics = {517.3, 516.5, 318.6, 255.3};
    c.distortion = {0.2624, -0.9531, -0.0054, 0.0026, 1.1633};
  } else if (contains(name, "freiburg2") || contains(name, "fr2")) {
    c.intrinsics = {520.9, 521.0, 325.1, 249.7};
    c.distortion = {0.2312, -0.7849, -0.0033, -0.0001, 0.9172};
  } else if (contains(name, "freiburg3") || contains(name, "fr3")) {
    c.intrinsics = {535.4, 539.2, 320.1, 247.6};
  } else {
    return std::nullopt;
  }
  return c;
}

std::vector<FrameRecord> tum_records(const fs::path& root, const ReaderOptions& options, double depth_factor) {
  const fs::path rgb_list = root / "rgb.txt";
  FSLAM_CHECK(fs::is_regular_file(rgb_list), root.string(), ": no rgb.txt (not a TUM/ETH3D sequence)");
  std::vector<Stamped> rgb = read_stamped_list(rgb_list);
  FSLAM_CHECK(!rgb.empty(), rgb_list.string(), ": empty sequence (no images listed)");
  std::vector<FrameRecord> records;
  for (const Stamped& s : rgb) {
    FrameRecord r;
    r.image = root / s.value;
    r.timestamp = s.stamp;
    records.push_back(r);
  }
  if (fs::is_regular_file(root / "depth.txt")) {
    std::vector<Stamped> depth = read_stamped_list(root / "depth.txt");
    sort_by(depth, [](const Stamped& s) { return s.stamp; });
    for (FrameRecord& r : records) {
      const int64_t k = nearest(
          depth, [](const Stamped& s) { return s.stamp; }, r.timestamp, options.max_time_diff);
      if (k >= 0) {
        r.depth = root / depth[static_cast<size_t>(k)].value;
        r.depth_scale = depth_factor;
      }
    }
  }
  const fs::path gt = base::ground_truth_path(base::dataset_info(base::Dataset::kTum), root);
  const fs::path per_image = root / "truth_cam_poses.txt";
  if (fs::is_regular_file(gt)) {
    const base::Trajectory poses = read_ground_truth(gt);
    std::vector<size_t> order(poses.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    sort_by(order, [&](size_t i) { return poses.stamps[i]; });
    for (FrameRecord& r : records) {
      const int64_t k = nearest(
          order, [&](size_t i) { return poses.stamps[i]; }, r.timestamp, options.max_time_diff);
      if (k >= 0) r.cam_from_world = poses.world_from_cam(order[static_cast<size_t>(k)]).inverse();
    }
  } else if (fs::is_regular_file(per_image)) {
    const base::Trajectory poses = read_ground_truth(per_image);
    FSLAM_CHECK(poses.size() == records.size(), per_image.string(), ": ", poses.size(), " poses for ", records.size(),
                " images in ", rgb_list.string(), " (one row per image expected)");
    for (size_t i = 0; i < records.size(); ++i) {
      records[i].cam_from_world = poses.world_from_cam(i).inverse();
      records[i].timestamp = poses.stamps[i];
    }
  }
  return records;
}

Camera tum_camera(const fs::path& root, const fs::path& first_image) {
  const cv::Size size = image_size(first_image);
  if (fs::is_regular_file(root / "calibration.txt")) {
    return read_calibration_file(root / "calibration.txt", size.width, size.height);
  }
  for (const auto& entry : fs::directory_iterator(root)) {
    if (entry.path().extension() != ".yaml") continue;
    const auto values = read_orbslam_yaml(entry.path());
    if (!values.count("fx")) continue;
    for (const char* key : {"fx", "fy", "cx", "cy"}) {
      FSLAM_CHECK(values.count(key), entry.path().string(), ": Camera.", key, " missing");
    }
    Camera c;
    c.width = size.width;
    c.height = size.height;
    c.intrinsics = {values.at("fx"), values.at("fy"), values.at("cx"), values.at("cy")};
    const char* dist_keys[] = {"k1", "k2", "p1", "p2", "k3"};
    for (int k = 0; k < 5; ++k) c.distortion[k] = values.count(dist_keys[k]) ? values.at(dist_keys[k]) : 0.0;
    return c;
  }
  const std::string name = fs::absolute(root).lexically_normal().string();
  std::optional<Camera> published = tum_published_camera(name);
  FSLAM_CHECK(published.has_value(), root.string(),
              ": no calibration.txt, no yaml with Camera.fx, and the folder name names no freiburg1/2/3 camera");
  FSLAM_CHECK(published->width == size.width && published->height == size.height, first_image.string(), ": image is ",
              size.width, "x", size.height, ", TUM's cameras are 640x480");
  return *published;
}

std::string sequence_name(const fs::path& root) {
  const fs::path p = fs::absolute(root).lexically_normal();
  return p.filename().empty() ? p.parent_path().filename().string() : p.filename().string();
}

std::vector<fs::path> list_images(const fs::path& dir, const std::string& suffix = "") {
  FSLAM_CHECK(fs::is_directory(dir), dir.string(), ": not a directory");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    const std::string fname = entry.path().filename().string();
    if (!suffix.empty()) {
      if (fname.size() >= suffix.size() && fname.compare(fname.size() - suffix.size(), suffix.size(), suffix) == 0)
        files.push_back(entry.path());
      continue;
    }
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff")
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

Camera read_calibration_file(const fs::path& path, int64_t width, int64_t height) {
  const std::vector<TableRow> rows = base::read_table(path, 4);
  FSLAM_CHECK(!rows.empty(), path.string(), ": no calibration line (expected 'fx fy cx cy [k1 k2 p1 p2 [k3]]')");
  const TableRow& row = rows.front();
  FSLAM_CHECK(row.fields.size() == 4 || row.fields.size() == 8 || row.fields.size() == 9, path.string(), ":", row.line,
              ": expected 4, 8 or 9 numbers (fx fy cx cy [k1 k2 p1 p2 [k3]]), got ", row.fields.size());
  Camera c;
  c.width = width;
  c.height = height;
  for (int k = 0; k < 4; ++k) c.intrinsics[k] = base::parse_number(path, row, k);
  for (size_t k = 4; k < row.fields.size(); ++k) c.distortion[k - 4] = base::parse_number(path, row, k);
  FSLAM_CHECK(c.intrinsics[0] != 0 && c.intrinsics[1] != 0, path.string(), ":", row.line, ": zero focal length");
  return c;
}

std::unique_ptr<Sequence> open_tum(const fs::path& root, const ReaderOptions& options) {
  options.check();
  std::vector<FrameRecord> records = tum_records(root, options, base::dataset_info(base::Dataset::kTum).depth_scale);
  Camera camera = tum_camera(root, records.front().image);
  return make_file_sequence("tum/" + sequence_name(root), camera, std::move(records), options);
}

std::unique_ptr<Sequence> open_eth3d(const fs::path& root, const ReaderOptions& options) {
  options.check();
  FSLAM_CHECK(fs::is_regular_file(root / "calibration.txt"), root.string(), ": no calibration.txt (ETH3D SLAM)");
  std::vector<FrameRecord> records = tum_records(root, options, base::dataset_info(base::Dataset::kEth3d).depth_scale);
  const cv::Size size = image_size(records.front().image);
  Camera camera = read_calibration_file(root / "calibration.txt", size.width, size.height);
  return make_file_sequence("eth3d/" + sequence_name(root), camera, std::move(records), options);
}

std::unique_ptr<Sequence> open_euroc(const fs::path& root, const ReaderOptions& options) {
  options.check();
  const fs::path mav0 = base::euroc_mav0(root);
  const fs::path cam0 = mav0 / "cam0";
  const fs::path csv = cam0 / "data.csv", yaml = cam0 / "sensor.yaml";
  FSLAM_CHECK(fs::is_regular_file(csv), root.string(), ": no mav0/cam0/data.csv (not a EuRoC sequence)");
  const base::EurocCamera sensor = base::read_euroc_camera(yaml);
  Camera camera;
  camera.width = sensor.width;
  camera.height = sensor.height;
  camera.intrinsics = sensor.intrinsics;
  if (sensor.radtan) std::copy(sensor.radtan->begin(), sensor.radtan->end(), camera.distortion.begin());

  std::vector<FrameRecord> records;
  std::vector<int64_t> stamps_ns;
  for (const TableRow& row : base::read_table(csv, 2)) {
    char* end = nullptr;
    const long long ns = std::strtoll(row.fields[0].c_str(), &end, 10);
    FSLAM_CHECK(*end == '\0' && ns > 0, csv.string(), ":", row.line, ": bad nanosecond stamp '", row.fields[0], "'");
    FrameRecord r;
    r.image = cam0 / "data" / row.fields[1];
    r.timestamp = static_cast<double>(ns) * 1e-9;
    stamps_ns.push_back(ns);
    records.push_back(r);
  }
  FSLAM_CHECK(!records.empty(), csv.string(), ": empty sequence (no images listed)");

  const base::DatasetInfo& euroc = base::dataset_info(base::Dataset::kEuroc);
  const fs::path gt = base::ground_truth_path(euroc, root);
  if (fs::is_regular_file(gt)) {
    const base::Trajectory world_from_cam =
        base::euroc_world_from_cam(base::read_euroc_trajectory(gt), sensor.body_from_cam);
    std::vector<size_t> order(world_from_cam.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    sort_by(order, [&](size_t i) { return world_from_cam.stamps[i]; });
    for (size_t i = 0; i < records.size(); ++i) {
      const int64_t k = nearest(
          order, [&](size_t j) { return world_from_cam.stamps[j]; }, static_cast<double>(stamps_ns[i]) * 1e-9,
          options.max_time_diff);
      if (k >= 0) {
        records[i].cam_from_world = world_from_cam.world_from_cam(order[static_cast<size_t>(k)]).inverse();
      }
    }
  }
  return make_file_sequence("euroc/" + sequence_name(mav0 == root ? root.parent_path() : root), camera,
                            std::move(records), options);
}

std::unique_ptr<Sequence> open_7scenes(const fs::path& seq_dir, const ReaderOptions& options) {
  options.check();
  const std::vector<fs::path> images = list_images(seq_dir, ".color.png");
  FSLAM_CHECK(!images.empty(), seq_dir.string(), ": empty sequence (no frame-XXXXXX.color.png)");
  std::vector<FrameRecord> records;
  for (size_t i = 0; i < images.size(); ++i) {
    const std::string fname = images[i].filename().string();
    const std::string stem = fname.substr(0, fname.size() - std::string(".color.png").size());
    FrameRecord r;
    r.image = images[i];
    r.timestamp = static_cast<double>(i) / options.fps;
    const fs::path pose = seq_dir / (stem + ".pose.txt");
    if (fs::is_regular_file(pose)) {
      const Eigen::Matrix4d m = base::read_pose_matrix(pose);  // camera→world, as `fslam evaluate` reads it
      const base::Rigid3d world_from_cam(Eigen::Quaterniond(Eigen::Matrix3d(m.topLeftCorner<3, 3>())),
                                         m.topRightCorner<3, 1>());
      r.cam_from_world = world_from_cam.inverse();
    }
    const fs::path depth = seq_dir / (stem + ".depth.png");
    if (fs::is_regular_file(depth)) {
      r.depth = depth;
      r.depth_scale = base::dataset_info(base::Dataset::kSevenScenes).depth_scale;
      r.depth_invalid_value = base::kSevenScenesInvalidDepth;
    }
    records.push_back(r);
  }
  Camera camera;
  const cv::Size size = image_size(records.front().image);
  camera.width = size.width;
  camera.height = size.height;
  camera.intrinsics = base::seven_scenes_intrinsics();
  return make_file_sequence("7scenes/" + sequence_name(seq_dir), camera, std::move(records), options);
}

std::unique_ptr<Sequence> open_tartanair(const fs::path& root, const ReaderOptions& options) {
  options.check();
  const std::vector<fs::path> images = list_images(root / "image_left", "_left.png");
  FSLAM_CHECK(!images.empty(), root.string(), ": empty sequence (no image_left/*_left.png)");
  const fs::path pose_file = base::ground_truth_path(base::dataset_info(base::Dataset::kTartanAir), root);
  base::Trajectory poses;
  if (fs::is_regular_file(pose_file)) {
    poses = base::read_tartanair_trajectory(pose_file);
    FSLAM_CHECK(poses.size() == images.size(), pose_file.string(), ": ", poses.size(), " poses for ", images.size(),
                " images in ", (root / "image_left").string());
  }
  std::vector<FrameRecord> records;
  for (size_t i = 0; i < images.size(); ++i) {
    FrameRecord r;
    r.image = images[i];
    r.timestamp = static_cast<double>(i) / options.fps;
    if (!poses.empty()) r.cam_from_world = poses.world_from_cam(i).inverse();
    const std::string fname = images[i].filename().string();
    const fs::path depth = root / "depth_left" / (fname.substr(0, fname.size() - 4) + "_depth.npy");
    if (fs::is_regular_file(depth)) r.depth = depth;
    records.push_back(r);
  }
  Camera camera;
  const cv::Size size = image_size(records.front().image);
  camera.width = size.width;
  camera.height = size.height;
  camera.intrinsics = base::tartanair_intrinsics(size.width, size.height);
  return make_file_sequence("tartanair/" + sequence_name(root), camera, std::move(records), options);
}

std::unique_ptr<Sequence> open_icl_nuim(const fs::path& root, const ReaderOptions& options) {
  options.check();
  std::vector<fs::path> images = list_images(root / "color");
  FSLAM_CHECK(!images.empty(), root.string(), ": empty sequence (no images in color/)");
  auto number = [](const fs::path& p) {
    const std::string s = p.stem().string();
    return is_number(s) ? std::stod(s) : 0.0;
  };
  std::stable_sort(images.begin(), images.end(),
                   [&](const fs::path& a, const fs::path& b) { return number(a) < number(b); });
  const fs::path pose_file = root / "pose.txt";
  std::vector<TableRow> rows;
  if (fs::is_regular_file(pose_file)) {
    rows = base::read_table(pose_file, 7);
    FSLAM_CHECK(rows.size() == images.size(), pose_file.string(), ": ", rows.size(), " poses for ", images.size(),
                " images");
  }
  std::vector<FrameRecord> records;
  for (size_t i = 0; i < images.size(); ++i) {
    FrameRecord r;
    r.image = images[i];
    r.timestamp = static_cast<double>(i) / options.fps;
    if (!rows.empty()) {
      // tx ty tz qx qy qz qw, camera→world.
      double v[7];
      for (size_t k = 0; k < 7; ++k) v[k] = base::parse_number(pose_file, rows[i], k);
      const base::Rigid3d world_from_cam(base::checked_quaternion(v[6], v[3], v[4], v[5], pose_file, rows[i].line),
                                         Eigen::Vector3d(v[0], v[1], v[2]));
      r.cam_from_world = world_from_cam.inverse();
    }
    const fs::path depth = root / "depth" / images[i].filename();
    if (fs::is_regular_file(depth)) {
      r.depth = depth;
      r.depth_scale = 5000.0;
    }
    records.push_back(r);
  }
  Camera camera;
  const cv::Size size = image_size(records.front().image);
  camera.width = size.width;
  camera.height = size.height;
  camera.intrinsics = {481.2, -480.0, 319.5, 239.5};
  return make_file_sequence("icl_nuim/" + sequence_name(root), camera, std::move(records), options);
}

std::unique_ptr<Sequence> open_image_folder(const fs::path& dir, const fs::path& calibration,
                                            const ReaderOptions& options) {
  options.check();
  const std::vector<fs::path> images = list_images(dir);
  FSLAM_CHECK(!images.empty(), dir.string(), ": empty sequence (no images)");
  bool numeric = true;
  for (const fs::path& p : images) numeric = numeric && is_number(p.stem().string());
  std::vector<FrameRecord> records;
  for (size_t i = 0; i < images.size(); ++i) {
    FrameRecord r;
    r.image = images[i];
    r.timestamp = numeric ? std::stod(images[i].stem().string()) : static_cast<double>(i) / options.fps;
    records.push_back(r);
  }
  if (numeric) sort_by(records, [](const FrameRecord& r) { return r.timestamp; });
  const cv::Size size = image_size(records.front().image);
  const fs::path calib = calibration.empty() ? dir / "calibration.txt" : calibration;
  Camera camera = read_calibration_file(calib, size.width, size.height);
  return make_file_sequence("images/" + sequence_name(dir), camera, std::move(records), options);
}

namespace {

class VideoSequence final : public Sequence {
 public:
  VideoSequence(const fs::path& path, const fs::path& calibration, const ReaderOptions& options)
      : path_(path), options_(options) {
    options.check();
    FSLAM_CHECK(fs::is_regular_file(path), path.string(), ": video file missing");
    open();
    const int64_t count = static_cast<int64_t>(capture_.get(cv::CAP_PROP_FRAME_COUNT));
    FSLAM_CHECK(count > 0, path.string(), ": empty video (or frame count unknown)");
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    fps_ = fps > 0 ? fps : options.fps;
    for (int64_t i = options.start; i < count; i += options.stride) {
      if (options.max_frames > 0 && static_cast<int64_t>(source_.size()) >= options.max_frames) break;
      source_.push_back(i);
    }
    FSLAM_CHECK(!source_.empty(), path.string(), ": no frames left after start=", options.start);
    camera_ = read_calibration_file(calibration, static_cast<int64_t>(capture_.get(cv::CAP_PROP_FRAME_WIDTH)),
                                    static_cast<int64_t>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT)));
    resize_ = make_resize_crop(camera_.width, camera_.height, options_);
    pinhole_ = pinhole_target(camera_, options_);
    if (pinhole_.remap) undistort_ = make_undistort_maps(camera_, pinhole_);
  }

  int64_t size() const override { return static_cast<int64_t>(source_.size()); }
  std::string name() const override { return "video/" + path_.stem().string(); }
  std::array<double, 4> intrinsics() const override { return resize_.apply(pinhole_.intrinsics); }
  int64_t height() const override { return resize_.height; }
  int64_t width() const override { return resize_.width; }

  Frame read(int64_t index) override {
    FSLAM_CHECK(index >= 0 && index < size(), path_.string(), ": frame index ", index, " out of range [0, ", size(),
                ")");
    const int64_t target = source_[static_cast<size_t>(index)];
    if (target < next_) {  // backwards: reopen and decode forwards (exact, unlike container seeking)
      open();
    }
    cv::Mat bgr;
    while (next_ <= target) {
      FSLAM_CHECK(capture_.read(bgr) && !bgr.empty(), path_.string(), ": cannot decode frame ", next_);
      ++next_;
    }
    FSLAM_CHECK(bgr.cols == camera_.width && bgr.rows == camera_.height, path_.string(), ": frame ", target, " is ",
                bgr.cols, "x", bgr.rows, ", expected ", camera_.width, "x", camera_.height);
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, bgr.channels() == 1 ? cv::COLOR_GRAY2RGB : cv::COLOR_BGR2RGB);
    if (undistort_) rgb = undistort_->apply(rgb, cv::INTER_LINEAR);
    Frame frame;
    frame.index = index;
    frame.source_index = target;
    frame.timestamp = static_cast<double>(target) / fps_;
    frame.image = rgb_to_tensor(apply_resize_crop(rgb, resize_, cv::INTER_AREA));
    const auto k = intrinsics();
    frame.intrinsics = at::tensor(std::vector<double>(k.begin(), k.end()), at::kDouble);
    return frame;
  }

 private:
  void open() {
    capture_.release();
    FSLAM_CHECK(capture_.open(path_.string()), path_.string(), ": cannot open video");
    next_ = 0;
  }

  fs::path path_;
  ReaderOptions options_;
  cv::VideoCapture capture_;
  int64_t next_ = 0;
  double fps_ = 30;
  std::vector<int64_t> source_;
  Camera camera_;
  ResizeCrop resize_;
  PinholeTarget pinhole_;
  std::optional<UndistortMaps> undistort_;
};

}  // namespace

std::unique_ptr<Sequence> open_video(const fs::path& path, const fs::path& calibration, const ReaderOptions& options) {
  return std::make_unique<VideoSequence>(path, calibration, options);
}

std::unique_ptr<Sequence> open_dataset(const base::DatasetInfo& dataset, const fs::path& sequence_dir,
                                       const ReaderOptions& options) {
  switch (dataset.id) {
    case base::Dataset::kTum:
      return open_tum(sequence_dir, options);
    case base::Dataset::kEuroc:
      return open_euroc(sequence_dir, options);
    case base::Dataset::kEth3d:
      return open_eth3d(sequence_dir, options);
    case base::Dataset::kSevenScenes:
      return open_7scenes(sequence_dir, options);
    case base::Dataset::kTartanAir:
      return open_tartanair(sequence_dir, options);
  }
  throw Error("open_dataset: unknown dataset '" + dataset.name + "'");
}

std::unique_ptr<Sequence> open_sequence(const fs::path& path, const ReaderOptions& options,
                                        const fs::path& calibration) {
  FSLAM_CHECK(fs::exists(path), path.string(), ": no such file or directory");
  if (fs::is_regular_file(path)) {
    FSLAM_CHECK(!calibration.empty(), path.string(), ": a video needs an intrinsics file");
    return open_video(path, calibration, options);
  }
  if (fs::is_directory(path / "mav0") || fs::is_directory(path / "cam0")) return open_euroc(path, options);
  if (fs::is_directory(path / "image_left")) return open_tartanair(path, options);
  if (fs::is_regular_file(path / "frame-000000.color.png")) return open_7scenes(path, options);
  if (fs::is_regular_file(path / "rgb.txt")) {
    if (fs::is_regular_file(path / "calibration.txt")) return open_eth3d(path, options);
    return open_tum(path, options);
  }
  if (fs::is_directory(path / "color") && fs::is_regular_file(path / "pose.txt")) return open_icl_nuim(path, options);
  return open_image_folder(path, calibration, options);
}

}  // namespace fslam::data
