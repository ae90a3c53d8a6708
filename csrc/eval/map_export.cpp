#include "fslam/eval/map_export.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <tuple>

#include "fslam/base/atomic_file.h"
#include "fslam/base/json_value.h"
#include "fslam/base/run_folder.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace fs = std::filesystem;
namespace {

// Ours: the centre of the upper-left pixel at (0, 0); COLMAP's and nerfstudio's: at (0.5, 0.5).
constexpr double kCornerOriginShift = 0.5;
// Depth PNGs hold millimetres in 16 bits: nerfstudio's default depth_unit_scale_factor is 1e-3.
constexpr double kDepthPngUnitsPerMetre = 1000.0;
// The cloud of the nerfstudio and PLY exports (named after the run folder's, base/run_folder.h).
constexpr const char* kExportedCloud = base::RunFolder::kCloud;

void make_directories(const fs::path& dir) {
  std::error_code error;
  fs::create_directories(dir, error);
  FSLAM_CHECK(!error, "export-map: cannot create ", dir.string(), ": ", error.message());
}

void write_png(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> png;
  FSLAM_CHECK(cv::imencode(".png", image, png), "export-map: cannot encode ", path.string(), " as PNG");
  base::write_file_atomic(path, std::string(png.begin(), png.end()));
}

std::string image_name(const ResultKeyframe& k) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld.png", static_cast<long long>(k.frame_index));
  return name;
}

// The keyframe image at the camera's (working) resolution. The grid image holds 8×8 block means, whose centres are
// where cv::resize's half-pixel convention puts them.
void write_keyframe_image(const ResultKeyframe& k, const fs::path& path) {
  const cv::Mat image = cv::imread(k.image.string(), cv::IMREAD_COLOR);
  FSLAM_CHECK(!image.empty(), "export-map: cannot read the keyframe image ", k.image.string());
  cv::Mat resized = image;
  if (image.cols != k.camera.width || image.rows != k.camera.height)
    cv::resize(image, resized, cv::Size(k.camera.width, k.camera.height), 0, 0, cv::INTER_LINEAR);
  write_png(path, resized);
}

// 16-bit millimetres of depth = 1 / inverse depth, 0 where it does not fit (far points, points at infinity).
void write_depth_png(const ResultKeyframe& k, const fs::path& path) {
  const InverseDepthMap disp = read_inverse_depth(k.depth);
  cv::Mat depth(disp.height, disp.width, CV_16UC1);
  for (int v = 0; v < disp.height; ++v)
    for (int u = 0; u < disp.width; ++u) {
      const double millimetres = kDepthPngUnitsPerMetre / disp.values[v * disp.width + u];
      depth.at<uint16_t>(v, u) =
          std::isfinite(millimetres) && millimetres > 0 && millimetres < 65535.5 ? std::lround(millimetres) : 0;
    }
  write_png(path, depth);
}

using CameraKey = std::tuple<double, double, double, double, int, int>;
CameraKey key_of(const PinholeCamera& c) {
  return {c.fx, c.fy, c.cx, c.cy, c.width, c.height};
}

MapExportSummary export_colmap(const SlamResults& results, const fs::path& dir) {
  MapExportSummary summary;
  const fs::path sparse = dir / "sparse" / "0", images = dir / "images";
  make_directories(sparse);
  make_directories(images);
  std::map<CameraKey, int> camera_ids;
  std::ostringstream cameras, image_lines, points;
  cameras << std::setprecision(17) << "# Camera list with one line of data per camera:\n"
          << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n# Number of cameras: ";
  std::ostringstream camera_lines;
  camera_lines << std::setprecision(17);
  image_lines << std::setprecision(17) << "# Image list with two lines of data per image:\n"
              << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
              << "#   POINTS2D[] as (X, Y, POINT3D_ID)\n# Number of images: " << results.keyframes.size() << "\n";
  int image_id = 0;
  for (const ResultKeyframe& k : results.keyframes) {
    const auto [it, added] = camera_ids.emplace(key_of(k.camera), static_cast<int>(camera_ids.size()) + 1);
    if (added)
      camera_lines << it->second << " PINHOLE " << k.camera.width << " " << k.camera.height << " " << k.camera.fx << " "
                   << k.camera.fy << " " << k.camera.cx + kCornerOriginShift << " " << k.camera.cy + kCornerOriginShift
                   << "\n";
    const Eigen::Isometry3d cam_from_world = k.world_from_cam.inverse();
    Eigen::Quaterniond q(cam_from_world.rotation());
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // one of the two equal quaternions, for reproducible files
    const Eigen::Vector3d t = cam_from_world.translation();
    image_lines << ++image_id << " " << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << " " << t.x() << " "
                << t.y() << " " << t.z() << " " << it->second << " " << image_name(k) << "\n\n";
    write_keyframe_image(k, images / image_name(k));
    summary.written.push_back(images / image_name(k));
  }
  cameras << camera_ids.size() << "\n" << camera_lines.str();
  points << std::setprecision(9) << "# 3D point list with one line of data per point:\n"
         << "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
         << "# Number of points: " << results.cloud.points.size() << "\n";
  for (std::size_t i = 0; i < results.cloud.points.size(); ++i) {
    const Eigen::Vector3d& p = results.cloud.points[i];
    const auto& c = results.cloud.colours[i];
    points << i + 1 << " " << p.x() << " " << p.y() << " " << p.z() << " " << int{c[0]} << " " << int{c[1]} << " "
           << int{c[2]} << " 0\n";
  }
  for (const auto& [name, text] : {std::pair{"cameras.txt", cameras.str()}, std::pair{"images.txt", image_lines.str()},
                                   std::pair{"points3D.txt", points.str()}}) {
    base::write_file_atomic(sparse / name, text);
    summary.written.push_back(sparse / name);
  }
  summary.images = results.keyframes.size();
  summary.points = results.cloud.points.size();
  return summary;
}

MapExportSummary export_nerfstudio(const SlamResults& results, const fs::path& dir) {
  MapExportSummary summary;
  make_directories(dir / "images");
  make_directories(dir / "depths");
  std::ostringstream json;
  json << std::setprecision(17) << "{\n  \"camera_model\": \"OPENCV\",\n";
  if (!results.cloud.points.empty()) {
    base::write_ply(dir / kExportedCloud, results.cloud);
    summary.written.push_back(dir / kExportedCloud);
    json << "  \"ply_file_path\": \"" << kExportedCloud << "\",\n";
  }
  json << "  \"frames\": [";
  for (std::size_t i = 0; i < results.keyframes.size(); ++i) {
    const ResultKeyframe& k = results.keyframes[i];
    const std::string name = image_name(k);
    write_keyframe_image(k, dir / "images" / name);
    write_depth_png(k, dir / "depths" / name);
    summary.written.push_back(dir / "images" / name);
    summary.written.push_back(dir / "depths" / name);
    // OpenCV camera axes (x right, y down, z forward) → OpenGL's (x right, y up, z back).
    Eigen::Matrix4d world_from_gl_cam = k.world_from_cam.matrix();
    world_from_gl_cam.col(1) *= -1;
    world_from_gl_cam.col(2) *= -1;
    json << (i ? ",\n" : "\n") << "    {\n      \"file_path\": \"images/" << name << "\",\n"
         << "      \"depth_file_path\": \"depths/" << name << "\",\n"
         << "      \"fl_x\": " << k.camera.fx << ", \"fl_y\": " << k.camera.fy
         << ", \"cx\": " << k.camera.cx + kCornerOriginShift << ", \"cy\": " << k.camera.cy + kCornerOriginShift
         << ", \"w\": " << k.camera.width << ", \"h\": " << k.camera.height << ",\n      \"transform_matrix\": [";
    for (int r = 0; r < 4; ++r) {
      json << (r ? ", [" : "[");
      for (int c = 0; c < 4; ++c) json << (c ? ", " : "") << world_from_gl_cam(r, c);
      json << "]";
    }
    json << "]\n    }";
  }
  json << "\n  ]\n}\n";
  base::write_file_atomic(dir / "transforms.json", json.str());
  summary.written.push_back(dir / "transforms.json");
  summary.images = results.keyframes.size();
  summary.points = results.cloud.points.size();
  return summary;
}

MapExportSummary export_ply(const SlamResults& results, const fs::path& dir) {
  FSLAM_CHECK(!results.cloud.points.empty(), "export-map: ", base::RunFolder(results.dir).cloud().string(),
              " is missing or empty: no cloud to export");
  make_directories(dir);
  base::write_ply(dir / kExportedCloud, results.cloud);
  MapExportSummary summary;
  summary.written.push_back(dir / kExportedCloud);
  summary.points = results.cloud.points.size();
  return summary;
}

std::vector<std::string> data_lines(const fs::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in, "COLMAP model: cannot open ", path.string());
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

}  // namespace

MapFormat parse_map_format(const std::string& name) {
  if (name == "colmap") return MapFormat::kColmap;
  if (name == "nerfstudio") return MapFormat::kNerfstudio;
  if (name == "ply") return MapFormat::kPly;
  throw Error("export-map: unknown --format '" + name + "' (expected colmap, nerfstudio or ply)");
}

MapExportSummary export_map(const SlamResults& results, MapFormat format, const fs::path& dir) {
  FSLAM_CHECK(format == MapFormat::kPly || !results.keyframes.empty(), "export-map: ", results.dir.string(),
              " has no keyframes");
  switch (format) {
    case MapFormat::kColmap:
      return export_colmap(results, dir);
    case MapFormat::kNerfstudio:
      return export_nerfstudio(results, dir);
    case MapFormat::kPly:
      return export_ply(results, dir);
  }
  throw Error("export-map: unhandled format");
}

ColmapModel read_colmap_model(const fs::path& dir) {
  ColmapModel model;
  const fs::path cameras = dir / "cameras.txt", images = dir / "images.txt", points = dir / "points3D.txt";
  const std::vector<std::string> camera_lines = data_lines(cameras);
  for (std::size_t n = 0; n < camera_lines.size(); ++n) {
    if (camera_lines[n].empty() || camera_lines[n][0] == '#') continue;
    std::istringstream fields(camera_lines[n]);
    int id = 0;
    std::string model_name;
    PinholeCamera c;
    FSLAM_CHECK(
        fields >> id >> model_name >> c.width >> c.height >> c.fx >> c.fy >> c.cx >> c.cy && model_name == "PINHOLE",
        cameras.string(), ":", n + 1, ": expected 'CAMERA_ID PINHOLE WIDTH HEIGHT fx fy cx cy'");
    model.cameras[id] = c;
  }
  // Two lines per image; the second (the 2-D points) may be empty, so comments are skipped only before a pair.
  const std::vector<std::string> image_lines = data_lines(images);
  for (std::size_t n = 0; n < image_lines.size(); ++n) {
    if (image_lines[n].empty() || image_lines[n][0] == '#') continue;
    std::istringstream fields(image_lines[n]);
    ColmapImage image;
    double qw, qx, qy, qz;
    Eigen::Vector3d& t = image.cam_from_world_translation;
    FSLAM_CHECK(fields >> image.id >> qw >> qx >> qy >> qz >> t.x() >> t.y() >> t.z() >> image.camera_id >> image.name,
                images.string(), ":", n + 1, ": expected 'IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME'");
    FSLAM_CHECK(model.cameras.count(image.camera_id), images.string(), ":", n + 1, ": camera ", image.camera_id,
                " is not in ", cameras.string());
    image.cam_from_world_rotation = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
    model.images.push_back(image);
    ++n;  // the 2-D points line
  }
  const std::vector<std::string> point_lines = data_lines(points);
  for (std::size_t n = 0; n < point_lines.size(); ++n) {
    if (point_lines[n].empty() || point_lines[n][0] == '#') continue;
    std::istringstream fields(point_lines[n]);
    long long id;
    Eigen::Vector3f p;
    int r, g, b;
    double error;
    FSLAM_CHECK(fields >> id >> p.x() >> p.y() >> p.z() >> r >> g >> b >> error, points.string(), ":", n + 1,
                ": expected 'POINT3D_ID X Y Z R G B ERROR TRACK[]'");
    model.points.points.push_back(p.cast<double>());
    model.points.colours.push_back({static_cast<uint8_t>(r), static_cast<uint8_t>(g), static_cast<uint8_t>(b)});
  }
  return model;
}

std::vector<NerfstudioFrame> read_nerfstudio_transforms(const fs::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in, "nerfstudio: cannot open ", path.string());
  std::stringstream text;
  text << in.rdbuf();
  const base::JsonValue root = base::parse_json(text.str(), path.string());
  std::vector<NerfstudioFrame> frames;
  const base::JsonValue& list = root.at("frames", path.string());
  for (std::size_t i = 0; i < list.array.size(); ++i) {
    const base::JsonValue& f = list.array[i];
    const std::string context = path.string() + ": frames[" + std::to_string(i) + "]";
    NerfstudioFrame frame;
    frame.file_path = f.at("file_path", context).as_string(context + ".file_path");
    if (f.has("depth_file_path")) frame.depth_file_path = f.at("depth_file_path").as_string(context);
    // Per-frame intrinsics, else the file's shared ones.
    const auto number = [&](const char* key) {
      return (f.has(key) ? f.at(key) : root.at(key, context)).as_number(context + "." + key);
    };
    frame.camera.fx = number("fl_x");
    frame.camera.fy = number("fl_y");
    frame.camera.cx = number("cx");
    frame.camera.cy = number("cy");
    frame.camera.width = static_cast<int>(number("w"));
    frame.camera.height = static_cast<int>(number("h"));
    const base::JsonValue& m = f.at("transform_matrix", context);
    FSLAM_CHECK(m.array.size() == 4, context, ".transform_matrix: expected 4 rows");
    for (int r = 0; r < 4; ++r) {
      FSLAM_CHECK(m.array[r].array.size() == 4, context, ".transform_matrix: row ", r, " needs 4 numbers");
      for (int c = 0; c < 4; ++c) frame.transform_matrix(r, c) = m.array[r].array[c].as_number(context);
    }
    frames.push_back(frame);
  }
  return frames;
}

}  // namespace fslam::eval
