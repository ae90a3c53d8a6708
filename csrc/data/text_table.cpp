#include "text_table.h"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "fslam/util/check.h"

namespace fslam::data {

std::vector<TableRow> read_table(const std::filesystem::path& path, size_t min_fields) {
  std::ifstream in(path);
  FSLAM_CHECK(in.good(), path.string(), ": cannot open file");
  std::vector<TableRow> rows;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    TableRow row;
    row.line = number;
    size_t pos = first;
    while (pos < line.size()) {
      const size_t end = line.find_first_of(" \t,", pos);
      const std::string field = line.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
      if (!field.empty()) row.fields.push_back(field);
      if (end == std::string::npos) break;
      pos = end + 1;
    }
    FSLAM_CHECK(row.fields.size() >= min_fields, path.string(), ":", number, ": expected at least ", min_fields,
                " fields, got ", row.fields.size(), ": '", line, "'");
    rows.push_back(std::move(row));
  }
  return rows;
}

double parse_double(const std::filesystem::path& path, const TableRow& row, size_t k) {
  FSLAM_CHECK(k < row.fields.size(), path.string(), ":", row.line, ": missing field ", k + 1);
  const std::string& text = row.fields[k];
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  FSLAM_CHECK(end != text.c_str() && *end == '\0' && std::isfinite(value), path.string(), ":", row.line,
              ": field ", k + 1, " is not a finite number: '", text, "'");
  return value;
}

namespace {
Eigen::Quaterniond quat(const Pose7& p) { return Eigen::Quaterniond(p[6], p[3], p[4], p[5]); }
Pose7 make_pose(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  return {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
}
}  // namespace

Pose7 invert_pose(const Pose7& pose) {
  const Eigen::Quaterniond q = quat(pose).normalized();
  const Eigen::Quaterniond qi = q.conjugate();
  const Eigen::Vector3d t(pose[0], pose[1], pose[2]);
  return make_pose(-(qi * t), qi);
}

Pose7 compose_poses(const Pose7& a, const Pose7& b) {
  const Eigen::Quaterniond qa = quat(a).normalized(), qb = quat(b).normalized();
  const Eigen::Vector3d ta(a[0], a[1], a[2]), tb(b[0], b[1], b[2]);
  return make_pose(qa * tb + ta, (qa * qb).normalized());
}

Pose7 pose_from_matrix(const double* rows, const std::filesystem::path& path, int line) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = rows[4 * i + j];
  const double ortho = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  FSLAM_CHECK(ortho < 1e-3 && r.determinant() > 0, path.string(), ":", line,
              ": the rotation block is not a rotation (|RᵀR − I| = ", ortho, ")");
  Eigen::Quaterniond q(r);
  q.normalize();
  return make_pose(Eigen::Vector3d(rows[3], rows[7], rows[11]), q);
}

Pose7 checked_pose(Pose7 pose, const std::filesystem::path& path, int line) {
  const double norm = std::sqrt(pose[3] * pose[3] + pose[4] * pose[4] + pose[5] * pose[5] + pose[6] * pose[6]);
  FSLAM_CHECK(std::isfinite(norm) && norm > 1e-6, path.string(), ":", line, ": quaternion has zero norm");
  for (int k = 3; k < 7; ++k) pose[k] /= norm;
  return pose;
}

}  // namespace fslam::data
