#include "fslam/eval/viewer_page.h"

#include <fstream>
#include <iomanip>
#include <sstream>

#include "fslam/base/atomic_file.h"
#include "fslam/eval/trajectory_metrics.h"
#include "fslam/util/check.h"
#include "viewer_page_template.h"

namespace fslam::eval {
namespace fs = std::filesystem;
namespace {

std::string base64(const void* data, std::size_t size) {
  static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const unsigned value =
        (bytes[i] << 16) | (i + 1 < size ? bytes[i + 1] << 8 : 0) | (i + 2 < size ? bytes[i + 2] : 0);
    out += alphabet[(value >> 18) & 63];
    out += alphabet[(value >> 12) & 63];
    out += i + 1 < size ? alphabet[(value >> 6) & 63] : '=';
    out += i + 2 < size ? alphabet[value & 63] : '=';
  }
  return out;
}

template <typename T>
std::string base64_of(const std::vector<T>& values) {
  return base64(values.data(), values.size() * sizeof(T));
}

// A JSON string that is also safe inside a <script> element (no "</script>").
std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '<') {
      out += "\\u003c";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char escaped[8];
      std::snprintf(escaped, sizeof(escaped), "\\u%04x", c);
      out += escaped;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string file_as_data_url(const fs::path& path, const char* mime) {
  std::ifstream in(path, std::ios::binary);
  FSLAM_CHECK(in, "viewer: cannot read ", path.string());
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return std::string("data:") + mime + ";base64," + base64(bytes.data(), bytes.size());
}

// [tx ty tz qx qy qz qw] of a camera→world pose.
std::vector<float> pose_values(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  return {static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z()), static_cast<float>(q.x()),
          static_cast<float>(q.y()), static_cast<float>(q.z()), static_cast<float>(q.w())};
}

}  // namespace

void ViewerOptions::check() const {
  FSLAM_CHECK(max_points > 0, "viewer: --max-points must be positive");
}

base::Trajectory ground_truth_in_estimate_frame(const base::Trajectory& ground_truth,
                                                const base::Trajectory& estimate) {
  const AteResult ate = compute_ate(ground_truth, estimate);  // the evaluation's defaults: Sim(3), evo association
  const Similarity3& est_to_ref = ate.transform;
  base::Trajectory out;
  out.source = ground_truth.source;
  for (std::size_t i = 0; i < ate.ref.size(); ++i) {
    const Eigen::Vector3d position =
        est_to_ref.rotation.transpose() * (ate.ref.positions[i] - est_to_ref.translation) / est_to_ref.scale;
    const Eigen::Quaterniond orientation(est_to_ref.rotation.transpose() * ate.ref.orientations[i].toRotationMatrix());
    out.push_back(ate.ref.has_stamps() ? ate.ref.stamps[i] : NAN, position, orientation);
  }
  return out;
}

std::string viewer_page_html(const SlamResults& results, const ViewerOptions& options, ViewerPageInfo* info) {
  options.check();
  const std::size_t total = results.cloud.points.size();
  const std::size_t shown = std::min(total, options.max_points);
  // A uniform subsample: every (total / shown)-th point, by exact integer steps.
  std::vector<float> points;
  std::vector<uint8_t> colours;
  points.reserve(3 * shown);
  colours.reserve(3 * shown);
  for (std::size_t k = 0; k < shown; ++k) {
    const std::size_t i = static_cast<std::size_t>(static_cast<unsigned __int128>(k) * total / shown);
    for (int axis = 0; axis < 3; ++axis) points.push_back(static_cast<float>(results.cloud.points[i][axis]));
    colours.insert(colours.end(), results.cloud.colours[i].begin(), results.cloud.colours[i].end());
  }
  std::vector<float> trajectory;
  for (std::size_t i = 0; i < results.trajectory.size(); ++i) {
    const std::vector<float> pose = pose_values(results.trajectory.positions[i], results.trajectory.orientations[i]);
    trajectory.insert(trajectory.end(), pose.begin(), pose.end());
  }
  std::vector<float> ground_truth;
  if (options.ground_truth)
    for (const Eigen::Vector3d& p : options.ground_truth->positions)
      ground_truth.insert(ground_truth.end(),
                          {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
  std::ostringstream json;
  json << std::setprecision(9)
       << "{\"title\": " << json_string(options.title.empty() ? results.dir.filename().string() : options.title)
       << ", \"points_total\": " << total << ", \"points\": \"" << base64_of(points) << "\", \"colours\": \""
       << base64_of(colours) << "\", \"trajectory\": \"" << base64_of(trajectory) << "\", \"ground_truth\": \""
       << base64_of(ground_truth) << "\", \"keyframes\": [";
  for (std::size_t i = 0; i < results.keyframes.size(); ++i) {
    const ResultKeyframe& k = results.keyframes[i];
    const std::vector<float> pose =
        pose_values(k.world_from_cam.translation(), Eigen::Quaterniond(k.world_from_cam.rotation()));
    json << (i ? ",\n" : "\n") << "{\"frame\": " << k.frame_index << ", \"pose\": [";
    for (std::size_t j = 0; j < pose.size(); ++j) json << (j ? ", " : "") << pose[j];
    json << "], \"camera\": [" << k.camera.fx << ", " << k.camera.fy << ", " << k.camera.cx << ", " << k.camera.cy
         << ", " << k.camera.width << ", " << k.camera.height << "], \"image\": \""
         << file_as_data_url(k.image, "image/png") << "\"}";
  }
  json << "]}";
  std::string page = detail::kViewerPageTemplate;
  const std::string placeholder = "@VIEWER_DATA@";
  const std::size_t at = page.find(placeholder);
  page.replace(at, placeholder.size(), json.str());
  if (info) {
    info->points_shown = shown;
    info->points_total = total;
    info->bytes = page.size();
  }
  return page;
}

ViewerPageInfo write_viewer_page(const fs::path& path, const SlamResults& results, const ViewerOptions& options) {
  ViewerPageInfo info;
  base::write_file_atomic(path, viewer_page_html(results, options, &info));
  return info;
}

}  // namespace fslam::eval
