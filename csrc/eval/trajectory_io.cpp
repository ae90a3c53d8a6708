#include "fslam/eval/trajectory_io.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "fslam/io/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

// A data line of a file: its 1-based number and its fields.
struct Row {
  std::size_t line = 0;
  std::vector<std::string> fields;
};

enum class Split {
  kSingleSpace,  // evo strict: every single ' ' separates (empty fields possible)
  kWhitespace,   // runs of spaces / tabs
  kTolerant,     // runs of spaces, tabs, commas (TUM tools)
  kComma,        // every ',' separates, fields trimmed (EuRoC csv)
};

std::string strip_cr(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

std::vector<std::string> split(const std::string& line, Split mode) {
  std::vector<std::string> fields;
  if (mode == Split::kSingleSpace || mode == Split::kComma) {
    const char sep = mode == Split::kSingleSpace ? ' ' : ',';
    std::size_t start = 0;
    while (true) {
      const std::size_t end = line.find(sep, start);
      std::string field = line.substr(start, end == std::string::npos ? std::string::npos : end - start);
      if (mode == Split::kComma) {
        const std::size_t a = field.find_first_not_of(" \t");
        const std::size_t b = field.find_last_not_of(" \t");
        field = a == std::string::npos ? std::string() : field.substr(a, b - a + 1);
      }
      fields.push_back(field);
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return fields;
  }
  const char* seps = mode == Split::kWhitespace ? " \t" : " \t,";
  std::size_t pos = line.find_first_not_of(seps);
  while (pos != std::string::npos) {
    const std::size_t end = line.find_first_of(seps, pos);
    fields.push_back(line.substr(pos, end == std::string::npos ? std::string::npos : end - pos));
    pos = end == std::string::npos ? std::string::npos : line.find_first_not_of(seps, end);
  }
  return fields;
}

bool is_blank(const std::string& line) { return line.find_first_not_of(" \t") == std::string::npos; }

bool is_comment(const std::string& line, bool allow_leading_space) {
  if (allow_leading_space) {
    const std::size_t a = line.find_first_not_of(" \t");
    return a != std::string::npos && line[a] == '#';
  }
  return !line.empty() && line[0] == '#';
}

// Reads all lines; strips a UTF-8 BOM and trailing '\r'.
std::vector<std::string> read_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in.good(), "cannot open trajectory file ", path.string());
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(strip_cr(line));
  if (!lines.empty() && lines[0].size() >= 3 && lines[0].compare(0, 3, "\xEF\xBB\xBF") == 0) lines[0].erase(0, 3);
  return lines;
}

double parse_number(const std::string& field, const std::filesystem::path& path, std::size_t line, std::size_t k) {
  FSLAM_CHECK(!field.empty(), path.string(), ":", line, ": field ", k + 1,
              " is empty (two separators in a row or a trailing separator?)");
  const char* begin = field.c_str();
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(begin, &end);
  FSLAM_CHECK(end != begin && *end == '\0', path.string(), ":", line, ": field ", k + 1, " '", field,
              "' is not a number");
  FSLAM_CHECK(std::isfinite(value), path.string(), ":", line, ": field ", k + 1, " '", field, "' is not finite");
  return value;
}

Eigen::Quaterniond checked_quaternion(double w, double x, double y, double z, const std::filesystem::path& path,
                                      std::size_t line) {
  Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  FSLAM_CHECK(norm > 1e-6, path.string(), ":", line, ": quaternion has zero norm");
  FSLAM_CHECK(std::isfinite(norm), path.string(), ":", line, ": quaternion norm overflows (components too large)");
  q.coeffs() /= norm;
  return q;
}

// The rotation nearest to `r` (files round to 6-9 digits): U·diag(1, 1, ±1)·Vᵀ of its SVD; throws when `r` is
// far from any rotation.
Eigen::Quaterniond nearest_rotation(const Eigen::Matrix3d& r, const std::filesystem::path& path, std::size_t line) {
  FSLAM_CHECK(r.determinant() > 0.5 && r.determinant() < 1.5, path.string(), ":", line,
              ": the 3x3 part is not a rotation (determinant ", r.determinant(), ")");
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v_t = svd.matrixV().transpose();
  Eigen::Matrix3d rot = u * v_t;
  if (rot.determinant() < 0) rot = u * Eigen::Vector3d(1, 1, -1).asDiagonal() * v_t;
  FSLAM_CHECK((rot - r).cwiseAbs().maxCoeff() < 0.1, path.string(), ":", line,
              ": the 3x3 part is not a rotation matrix");
  return Eigen::Quaterniond(rot).normalized();
}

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
Trajectory read_fixed_layout(const std::filesystem::path& path, Split mode, std::size_t fields, bool at_least,
                             const char* layout, AddPose add) {
  const std::vector<std::string> lines = read_lines(path);
  Trajectory t;
  t.source = path.string();
  std::vector<double> values(fields);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    const std::size_t number = i + 1;
    if (is_blank(line) || is_comment(line, true)) continue;
    const std::vector<std::string> parts = split(line, mode);
    FSLAM_CHECK(at_least ? parts.size() >= fields : parts.size() == fields, path.string(), ":", number, ": expected ",
                at_least ? ">= " : "", fields, mode == Split::kComma ? " comma-separated" : "", " fields (", layout,
                "), got ", parts.size());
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
    case TrajectoryFormat::kAuto: return "auto";
    case TrajectoryFormat::kTum: return "tum";
    case TrajectoryFormat::kEuroc: return "euroc";
    case TrajectoryFormat::kKitti: return "kitti";
    case TrajectoryFormat::kTartanair: return "tartanair";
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
      const std::vector<std::string> fields = split(line, Split::kComma);
      if (fields.size() >= 8 && looks_like_integer(fields[0])) return TrajectoryFormat::kEuroc;
    }
    const std::vector<std::string> fields = split(line, Split::kTolerant);
    if (fields.size() == 12 && !commas) return TrajectoryFormat::kKitti;
    if (fields.size() == 8) return TrajectoryFormat::kTum;
    if (fields.size() == 7 && !commas) return TrajectoryFormat::kTartanair;
    throw Error(detail::concat("cannot detect the format of ", path.string(), ": line ", i + 1, " has ",
                               fields.size(),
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
    const std::vector<std::string> fields = split(line, strict ? Split::kSingleSpace : Split::kTolerant);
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
  return read_fixed_layout(path, Split::kComma, 8, true, "t_ns, px, py, pz, qw, qx, qy, qz",
                           [&](const std::vector<double>& v, std::size_t number, Trajectory& t) {
                             t.stamps.push_back(v[0] / 1e9);
                             t.positions.emplace_back(v[1], v[2], v[3]);
                             t.orientations.push_back(checked_quaternion(v[4], v[5], v[6], v[7], path, number));
                           });
}

Trajectory read_kitti_trajectory(const std::filesystem::path& path) {
  return read_fixed_layout(path, Split::kWhitespace, 12, false, "row-major 3x4 [R|t]",
                           [&](const std::vector<double>& v, std::size_t number, Trajectory& t) {
                             Eigen::Matrix3d r;
                             r << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
                             t.positions.emplace_back(v[3], v[7], v[11]);
                             t.orientations.push_back(nearest_rotation(r, path, number));
                           });
}

Trajectory read_tartanair_trajectory(const std::filesystem::path& path) {
  return read_fixed_layout(path, Split::kWhitespace, 7, false, "tx ty tz qx qy qz qw",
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
    const std::vector<std::string> fields = split(lines[i], Split::kWhitespace);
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
    case TrajectoryFormat::kTum: return read_tum_trajectory(path, options.strict_tum, options.stamp_unit);
    case TrajectoryFormat::kEuroc: return read_euroc_trajectory(path);
    case TrajectoryFormat::kKitti: return read_kitti_trajectory(path);
    case TrajectoryFormat::kTartanair: return read_tartanair_trajectory(path);
    case TrajectoryFormat::kAuto: break;
  }
  throw Error("read_trajectory: no format for " + path.string());
}

void write_tum_trajectory(const std::filesystem::path& path, const Trajectory& trajectory) {
  FSLAM_CHECK(trajectory.has_stamps() && trajectory.stamps.size() == trajectory.size(),
              "write_tum_trajectory: ", path.string(), ": the TUM format needs one stamp per pose");
  std::ostringstream out;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const Eigen::Vector3d& p = trajectory.positions[i];
    const Eigen::Quaterniond& q = trajectory.orientations[i];
    out << std::fixed << std::setprecision(9) << trajectory.stamps[i] << std::defaultfloat << std::setprecision(17);
    out << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' '
        << q.w() << '\n';
  }
  io::write_file_atomic(path, out.str());
}

}  // namespace fslam::eval
