#include "fslam/base/trajectory_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "fslam/base/atomic_file.h"
#include "fslam/base/text_table.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

// The sorted paths of `dir`'s regular files whose name starts with `prefix` and ends with `suffix`.
std::vector<std::filesystem::path> files_named(const std::filesystem::path& dir, const std::string& prefix,
                                               const std::string& suffix) {
  std::vector<std::filesystem::path> out;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.size() > prefix.size() + suffix.size() &&
        name.compare(0, prefix.size(), prefix) == 0 &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      out.push_back(entry.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

void check_not_empty(const Trajectory& t, const std::filesystem::path& path) {
  FSLAM_CHECK(!t.empty(), "trajectory file ", path.string(), " has no poses (empty or only comments)");
}

// The loop of the fixed-layout formats: every data line of `path` (blank and comment lines skipped) must hold
// `fields` numbers (at least that many with `at_least`); `add(values, line_number, trajectory)` turns them into a pose.
template <typename AddPose>
Trajectory read_fixed_layout(const std::filesystem::path& path, FieldSplit split, std::size_t fields, bool at_least,
                             const char* layout, AddPose add) {
  const std::vector<std::string> lines = read_lines(path);
  Trajectory t;
  t.source = path.string();
  std::vector<double> values(fields);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    const std::size_t number = i + 1;
    if (is_blank(line) || is_comment(line, true)) continue;
    const std::vector<std::string> parts = split_fields(line, split);
    FSLAM_CHECK(at_least ? parts.size() >= fields : parts.size() == fields, path.string(), ":", number, ": expected ",
                at_least ? ">= " : "", fields, split == FieldSplit::kComma ? " comma-separated" : "", " fields (",
                layout, "), got ", parts.size());
    for (std::size_t k = 0; k < fields; ++k) values[k] = parse_number(parts[k], path, number, k);
    add(values, number, t);
  }
  check_not_empty(t, path);
  return t;
}

bool looks_like_integer(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

}  // namespace

TrajectoryFormat parse_trajectory_format(const std::string& name) {
  if (name == "auto") return TrajectoryFormat::kAuto;
  if (name == "tum") return TrajectoryFormat::kTum;
  if (name == "euroc") return TrajectoryFormat::kEuroc;
  if (name == "kitti") return TrajectoryFormat::kKitti;
  if (name == "tartanair") return TrajectoryFormat::kTartanair;
  throw Error("unknown trajectory format '" + name + "' (expected auto, tum, euroc, kitti or tartanair)");
}

std::string to_string(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kAuto:
      return "auto";
    case TrajectoryFormat::kTum:
      return "tum";
    case TrajectoryFormat::kEuroc:
      return "euroc";
    case TrajectoryFormat::kKitti:
      return "kitti";
    case TrajectoryFormat::kTartanair:
      return "tartanair";
  }
  return "?";
}

TrajectoryFormat detect_trajectory_format(const std::filesystem::path& path) {
  const std::vector<std::string> lines = read_lines(path);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    if (is_blank(line) || is_comment(line, true)) continue;
    const bool commas = line.find(',') != std::string::npos;
    if (path.extension() == ".csv") return TrajectoryFormat::kEuroc;
    if (commas) {
      const std::vector<std::string> fields = split_fields(line, FieldSplit::kComma);
      if (fields.size() >= 8 && looks_like_integer(fields[0])) return TrajectoryFormat::kEuroc;
    }
    const std::vector<std::string> fields = split_fields(line, FieldSplit::kTolerant);
    if (fields.size() == 12 && !commas) return TrajectoryFormat::kKitti;
    if (fields.size() == 8) return TrajectoryFormat::kTum;
    if (fields.size() == 7 && !commas) return TrajectoryFormat::kTartanair;
    throw Error(
        detail::concat("cannot detect the format of ", path.string(), ": line ", i + 1, " has ", fields.size(),
                       " fields (TUM: 8, KITTI: 12, TartanAir: 7, EuRoC csv: >= 8 comma-separated); use --format"));
  }
  throw Error("trajectory file " + path.string() + " has no poses (empty or only comments)");
}

Trajectory read_tum_trajectory(const std::filesystem::path& path, bool strict, StampUnit stamp_unit) {
  const std::vector<std::string> lines = read_lines(path);
  Trajectory t;
  t.source = path.string();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    const std::size_t number = i + 1;
    if (strict) {
      if (is_comment(line, false)) continue;
      FSLAM_CHECK(!line.empty(), path.string(), ":", number, ": blank line (strict TUM format)");
    } else if (is_blank(line) || is_comment(line, true)) {
      continue;
    }
    const std::vector<std::string> fields =
        split_fields(line, strict ? FieldSplit::kSingleSpace : FieldSplit::kTolerant);
    FSLAM_CHECK(fields.size() == 8, path.string(), ":", number, ": expected 8 fields (t tx ty tz qx qy qz qw), got ",
                fields.size(), strict ? " (strict TUM: single spaces, no trailing delimiter)" : "");
    double v[8];
    for (std::size_t k = 0; k < 8; ++k) v[k] = parse_number(fields[k], path, number, k);
    t.stamps.push_back(v[0]);
    t.positions.emplace_back(v[1], v[2], v[3]);
    t.orientations.push_back(checked_quaternion(v[7], v[4], v[5], v[6], path, number));
  }
  check_not_empty(t, path);
  bool nanoseconds = stamp_unit == StampUnit::kNanoseconds;
  if (stamp_unit == StampUnit::kAuto) {
    for (double s : t.stamps) nanoseconds = nanoseconds || std::abs(s) > 1e12;
  }
  if (nanoseconds) {
    for (double& s : t.stamps) s /= 1e9;
  }
  return t;
}

Trajectory read_euroc_trajectory(const std::filesystem::path& path) {
  return read_fixed_layout(path, FieldSplit::kComma, 8, true, "t_ns, px, py, pz, qw, qx, qy, qz",
                           [&](const std::vector<double>& v, std::size_t number, Trajectory& t) {
                             t.stamps.push_back(v[0] / 1e9);
                             t.positions.emplace_back(v[1], v[2], v[3]);
                             t.orientations.push_back(checked_quaternion(v[4], v[5], v[6], v[7], path, number));
                           });
}

Trajectory read_kitti_trajectory(const std::filesystem::path& path) {
  return read_fixed_layout(path, FieldSplit::kWhitespace, 12, false, "row-major 3x4 [R|t]",
                           [&](const std::vector<double>& v, std::size_t number, Trajectory& t) {
                             Eigen::Matrix3d r;
                             r << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
                             t.positions.emplace_back(v[3], v[7], v[11]);
                             t.orientations.push_back(nearest_rotation(r, path, number));
                           });
}

Trajectory read_tartanair_trajectory(const std::filesystem::path& path) {
  return read_fixed_layout(path, FieldSplit::kWhitespace, 7, false, "tx ty tz qx qy qz qw",
                           [&](const std::vector<double>& v, std::size_t number, Trajectory& t) {
                             // NED → camera axes: [1, 2, 0, 4, 5, 3, 6].
                             t.positions.emplace_back(v[1], v[2], v[0]);
                             t.orientations.push_back(checked_quaternion(v[6], v[4], v[5], v[3], path, number));
                           });
}

Eigen::Matrix4d read_pose_matrix(const std::filesystem::path& path) {
  const std::vector<std::string> lines = read_lines(path);
  Eigen::Matrix4d m;
  int rows = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (is_blank(lines[i])) continue;
    FSLAM_CHECK(rows < 4, path.string(), ":", i + 1, ": more than 4 rows (expected a 4x4 matrix)");
    const std::vector<std::string> fields = split_fields(lines[i], FieldSplit::kWhitespace);
    FSLAM_CHECK(fields.size() == 4, path.string(), ":", i + 1,
                ": expected 4 numbers (a row of the 4x4 camera-to-world matrix), got ", fields.size());
    for (std::size_t c = 0; c < 4; ++c) m(rows, static_cast<Eigen::Index>(c)) = parse_number(fields[c], path, i + 1, c);
    ++rows;
  }
  FSLAM_CHECK(rows == 4, path.string(), ": expected a 4x4 matrix, got ", rows, " rows");
  FSLAM_CHECK(m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-6), path.string(),
              ": the last row of the matrix must be 0 0 0 1");
  m.topLeftCorner<3, 3>() = nearest_rotation(m.topLeftCorner<3, 3>(), path, 1).toRotationMatrix();
  return m;
}

Trajectory read_7scenes_trajectory(const std::filesystem::path& seq_dir, double frame_rate) {
  FSLAM_CHECK(frame_rate > 0 && std::isfinite(frame_rate), "7-Scenes: frame rate must be > 0, got ", frame_rate);
  FSLAM_CHECK(std::filesystem::is_directory(seq_dir), "7-Scenes: ", seq_dir.string(), " is not a directory");
  // Frame k is the k-th colour image in name order, as the data layer numbers them; without images, the k-th pose.
  std::vector<std::filesystem::path> frames = files_named(seq_dir, "frame-", ".color.png");
  const bool by_image = !frames.empty();
  if (!by_image) frames = files_named(seq_dir, "frame-", ".pose.txt");
  Trajectory t;
  t.source = seq_dir.string();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    std::filesystem::path pose = frames[k];
    if (by_image) {
      const std::string name = pose.filename().string();
      pose.replace_filename(name.substr(0, name.size() - std::string(".color.png").size()) + ".pose.txt");
      if (!std::filesystem::is_regular_file(pose)) continue;  // a frame without ground truth
    }
    const Eigen::Matrix4d m = read_pose_matrix(pose);
    t.stamps.push_back(static_cast<double>(k) / frame_rate);
    t.positions.emplace_back(m.topRightCorner<3, 1>());
    t.orientations.emplace_back(m.topLeftCorner<3, 3>());
  }
  FSLAM_CHECK(!t.empty(), "7-Scenes: no frame-XXXXXX.pose.txt in ", seq_dir.string());
  return t;
}

Trajectory read_trajectory(const std::filesystem::path& path, const TrajectoryReadOptions& options) {
  FSLAM_CHECK(std::filesystem::exists(path), "trajectory file ", path.string(), " does not exist");
  TrajectoryFormat format = options.format;
  if (format == TrajectoryFormat::kAuto) format = detect_trajectory_format(path);
  switch (format) {
    case TrajectoryFormat::kTum:
      return read_tum_trajectory(path, options.strict_tum, options.stamp_unit);
    case TrajectoryFormat::kEuroc:
      return read_euroc_trajectory(path);
    case TrajectoryFormat::kKitti:
      return read_kitti_trajectory(path);
    case TrajectoryFormat::kTartanair:
      return read_tartanair_trajectory(path);
    case TrajectoryFormat::kAuto:
      break;
  }
  throw Error("read_trajectory: no format for " + path.string());
}

namespace {

void check_writable(const std::filesystem::path& path, const Trajectory& trajectory) {
  FSLAM_CHECK(trajectory.orientations.size() == trajectory.size(), "writing ", path.string(), ": ", trajectory.size(),
              " positions but ", trajectory.orientations.size(), " orientations");
  FSLAM_CHECK(!trajectory.has_stamps() || trajectory.stamps.size() == trajectory.size(), "writing ", path.string(),
              ": ", trajectory.stamps.size(), " stamps for ", trajectory.size(), " poses");
}

// printf into a line buffer (a pose line is < 400 characters).
template <typename... Args>
void append_formatted(std::string& out, const char* format, Args... args) {
  char line[512];
  const int n = std::snprintf(line, sizeof(line), format, args...);
  out.append(line, static_cast<std::size_t>(std::min<int>(n, sizeof(line) - 1)));
}

}  // namespace

void write_tum_trajectory(const std::filesystem::path& path, const Trajectory& trajectory) {
  check_writable(path, trajectory);
  FSLAM_CHECK(trajectory.has_stamps() || trajectory.empty(), "write_tum_trajectory: ", path.string(),
              ": the TUM format needs one stamp per pose");
  base::write_file_atomic(path, format_tum_trajectory(trajectory));
}

std::string format_tum_trajectory(const Trajectory& trajectory) {
  std::string out;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const Eigen::Vector3d& p = trajectory.positions[i];
    const Eigen::Quaterniond& q = trajectory.orientations[i];
    append_formatted(out, "%.9f %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", trajectory.stamps[i], p.x(), p.y(), p.z(),
                     q.x(), q.y(), q.z(), q.w());
  }
  return out;
}

void write_euroc_trajectory(const std::filesystem::path& path, const Trajectory& trajectory) {
  check_writable(path, trajectory);
  FSLAM_CHECK(trajectory.has_stamps() || trajectory.empty(), "write_euroc_trajectory: ", path.string(),
              ": the EuRoC csv format needs one stamp per pose");
  std::string out = "#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x [],q_y [],q_z []\n";
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const Eigen::Vector3d& p = trajectory.positions[i];
    const Eigen::Quaterniond& q = trajectory.orientations[i];
    append_formatted(out, "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                     static_cast<long long>(std::llround(trajectory.stamps[i] * 1e9)), p.x(), p.y(), p.z(), q.w(),
                     q.x(), q.y(), q.z());
  }
  base::write_file_atomic(path, out);
}

void write_kitti_trajectory(const std::filesystem::path& path, const Trajectory& trajectory) {
  check_writable(path, trajectory);
  std::string out;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const Eigen::Matrix4d m = trajectory.matrix(i);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) append_formatted(out, r + c ? " %.17g" : "%.17g", m(r, c));
    out += '\n';
  }
  base::write_file_atomic(path, out);
}

void write_tartanair_trajectory(const std::filesystem::path& path, const Trajectory& trajectory) {
  check_writable(path, trajectory);
  std::string out;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    // Camera axes → NED (the inverse of the reader's reorder): (t_z, t_x, t_y, q_z, q_x, q_y, q_w).
    const Eigen::Vector3d& p = trajectory.positions[i];
    const Eigen::Quaterniond& q = trajectory.orientations[i];
    append_formatted(out, "%.12e %.12e %.12e %.12e %.12e %.12e %.12e\n", p.z(), p.x(), p.y(), q.z(), q.x(), q.y(),
                     q.w());
  }
  base::write_file_atomic(path, out);
}

void write_trajectory(const std::filesystem::path& path, const Trajectory& trajectory, TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kTum:
      return write_tum_trajectory(path, trajectory);
    case TrajectoryFormat::kEuroc:
      return write_euroc_trajectory(path, trajectory);
    case TrajectoryFormat::kKitti:
      return write_kitti_trajectory(path, trajectory);
    case TrajectoryFormat::kTartanair:
      return write_tartanair_trajectory(path, trajectory);
    case TrajectoryFormat::kAuto:
      break;
  }
  throw Error("write_trajectory: " + path.string() + ": name the format to write (tum, euroc, kitti or tartanair)");
}

}  // namespace fslam::base
