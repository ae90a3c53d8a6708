#include "fslam/eval/point_cloud_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <string>

#include "fslam/io/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

struct Property {
  std::string name;
  std::string type;
  int size = 0;
};

int type_size(const std::string& t) {
  static const std::map<std::string, int> sizes = {{"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},
                                                   {"short", 2}, {"ushort", 2},  {"int16", 2},  {"uint16", 2},
                                                   {"int", 4},   {"uint", 4},    {"int32", 4},  {"uint32", 4},
                                                   {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = sizes.find(t);
  return it == sizes.end() ? 0 : it->second;
}

double decode(const char* bytes, const std::string& t, bool swap) {
  char buf[8];
  const int n = type_size(t);
  std::memcpy(buf, bytes, static_cast<std::size_t>(n));
  if (swap) std::reverse(buf, buf + n);
  if (t == "float" || t == "float32") {
    float v;
    std::memcpy(&v, buf, 4);
    return v;
  }
  if (t == "double" || t == "float64") {
    double v;
    std::memcpy(&v, buf, 8);
    return v;
  }
  if (t == "char" || t == "int8") return static_cast<double>(static_cast<std::int8_t>(buf[0]));
  if (t == "uchar" || t == "uint8") return static_cast<double>(static_cast<std::uint8_t>(buf[0]));
  if (t == "short" || t == "int16") {
    std::int16_t v;
    std::memcpy(&v, buf, 2);
    return v;
  }
  if (t == "ushort" || t == "uint16") {
    std::uint16_t v;
    std::memcpy(&v, buf, 2);
    return v;
  }
  if (t == "int" || t == "int32") {
    std::int32_t v;
    std::memcpy(&v, buf, 4);
    return v;
  }
  std::uint32_t v;
  std::memcpy(&v, buf, 4);
  return v;
}

bool little_endian_host() {
  const std::uint16_t one = 1;
  char c;
  std::memcpy(&c, &one, 1);
  return c == 1;
}

}  // namespace

std::vector<Eigen::Vector3d> read_ply_points(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  FSLAM_CHECK(in.good(), "cannot open point cloud ", path.string());
  const std::string file = path.string();
  std::string line;
  std::size_t number = 0;
  auto next_line = [&]() {
    FSLAM_CHECK(static_cast<bool>(std::getline(in, line)), file, ": PLY header ends before end_header");
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
  };
  next_line();
  FSLAM_CHECK(line == "ply", file, ":1: not a PLY file (first line '", line, "')");
  std::string format;
  std::size_t vertices = 0;
  bool in_vertex = false, seen_vertex = false;
  std::vector<Property> props;
  while (true) {
    next_line();
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "end_header") break;
    if (key == "comment" || key == "obj_info" || key.empty()) continue;
    if (key == "format") {
      words >> format;
      FSLAM_CHECK(format == "ascii" || format == "binary_little_endian" || format == "binary_big_endian", file, ":",
                  number, ": unknown PLY format '", format, "'");
    } else if (key == "element") {
      std::string name;
      long long count = 0;  // signed: a size_t would read "-1" as 2^64 - 1
      FSLAM_CHECK(static_cast<bool>(words >> name >> count) && count >= 0, file, ":", number,
                  ": malformed element line");
      in_vertex = name == "vertex";
      if (in_vertex) {
        FSLAM_CHECK(!seen_vertex, file, ":", number, ": two vertex elements");
        FSLAM_CHECK(props.empty(), file, ":", number, ": the vertex element must come first");
        seen_vertex = true;
        vertices = static_cast<std::size_t>(count);
      }
    } else if (key == "property") {
      if (!in_vertex) continue;
      Property p;
      words >> p.type;
      FSLAM_CHECK(p.type != "list", file, ":", number, ": list properties on vertices are not supported");
      words >> p.name;
      p.size = type_size(p.type);
      FSLAM_CHECK(p.size > 0 && !p.name.empty(), file, ":", number, ": unknown property type '", p.type, "'");
      props.push_back(p);
    } else {
      throw Error(detail::concat(file, ":", number, ": unexpected PLY header line '", line, "'"));
    }
  }
  FSLAM_CHECK(!format.empty(), file, ": PLY header has no format line");
  FSLAM_CHECK(seen_vertex, file, ": PLY header has no vertex element");
  int ix = -1, iy = -1, iz = -1;
  for (std::size_t i = 0; i < props.size(); ++i) {
    if (props[i].name == "x") ix = static_cast<int>(i);
    if (props[i].name == "y") iy = static_cast<int>(i);
    if (props[i].name == "z") iz = static_cast<int>(i);
  }
  FSLAM_CHECK(ix >= 0 && iy >= 0 && iz >= 0, file, ": the vertex element lacks an x, y or z property");
  // The announced count is checked against the bytes left before anything is allocated for it: every vertex takes
  // `stride` bytes in a binary file, and at least two per value (a digit and a separator, none after the last
  // value of the file) in an ASCII one.
  std::size_t stride = 0;
  for (const Property& p : props) stride += static_cast<std::size_t>(p.size);
  const bool ascii = format == "ascii";
  const auto remaining = static_cast<std::size_t>(static_cast<std::streamoff>(std::filesystem::file_size(path)) -
                                                  static_cast<std::streamoff>(in.tellg()));
  const std::size_t capacity = (remaining + (ascii ? 1 : 0)) / (ascii ? 2 * props.size() : stride);
  FSLAM_CHECK(vertices <= capacity, file, ": ", vertices, " vertices announced, the ", remaining,
              " bytes after the header hold at most ", capacity);
  std::vector<Eigen::Vector3d> points;
  points.reserve(vertices);
  std::vector<double> values(props.size());
  if (ascii) {
    for (std::size_t v = 0; v < vertices; ++v) {
      FSLAM_CHECK(static_cast<bool>(std::getline(in, line)), file, ": ", vertices, " vertices announced, ", v,
                  " found");
      ++number;
      std::istringstream words(line);
      for (std::size_t i = 0; i < props.size(); ++i) {
        FSLAM_CHECK(static_cast<bool>(words >> values[i]), file, ":", number, ": vertex ", v, " has too few values");
      }
      points.emplace_back(values[static_cast<std::size_t>(ix)], values[static_cast<std::size_t>(iy)],
                          values[static_cast<std::size_t>(iz)]);
    }
  } else {
    const bool swap = (format == "binary_little_endian") != little_endian_host();
    std::vector<char> record(stride);
    for (std::size_t v = 0; v < vertices; ++v) {
      in.read(record.data(), static_cast<std::streamsize>(stride));
      FSLAM_CHECK(in.gcount() == static_cast<std::streamsize>(stride), file, ": ", vertices,
                  " vertices announced, the data ends at vertex ", v);
      std::size_t offset = 0;
      for (std::size_t i = 0; i < props.size(); ++i) {
        values[i] = decode(record.data() + offset, props[i].type, swap);
        offset += static_cast<std::size_t>(props[i].size);
      }
      points.emplace_back(values[static_cast<std::size_t>(ix)], values[static_cast<std::size_t>(iy)],
                          values[static_cast<std::size_t>(iz)]);
    }
  }
  for (std::size_t v = 0; v < points.size(); ++v)
    FSLAM_CHECK(points[v].allFinite(), file, ": vertex ", v, " is not finite");
  return points;
}

void write_ply_points(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& points, bool ascii) {
  std::ostringstream out(std::ios::binary);
  out << "ply\nformat "
      << (ascii                  ? "ascii"
          : little_endian_host() ? "binary_little_endian"
                                 : "binary_big_endian")
      << " 1.0\nelement vertex " << points.size() << "\n";
  const char* type = ascii ? "double" : "float";
  out << "property " << type << " x\nproperty " << type << " y\nproperty " << type << " z\nend_header\n";
  if (ascii) {
    out << std::setprecision(17);
    for (const auto& p : points) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  } else {
    for (const auto& p : points) {
      const float xyz[3] = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
      out.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));
    }
  }
  io::write_file_atomic(path, out.str());
}

}  // namespace fslam::eval
