#include "fslam/base/ply.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "fslam/base/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::base {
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

bool little_endian_host() {
  const uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

template <typename T>
T load(const char* bytes, bool swap) {
  char buf[sizeof(T)];
  std::memcpy(buf, bytes, sizeof(T));
  if (swap) std::reverse(buf, buf + sizeof(T));
  T v;
  std::memcpy(&v, buf, sizeof(T));
  return v;
}

double decode(const char* bytes, const std::string& t, bool swap) {
  if (t == "float" || t == "float32") return load<float>(bytes, swap);
  if (t == "double" || t == "float64") return load<double>(bytes, swap);
  if (t == "char" || t == "int8") return load<int8_t>(bytes, swap);
  if (t == "uchar" || t == "uint8") return load<uint8_t>(bytes, swap);
  if (t == "short" || t == "int16") return load<int16_t>(bytes, swap);
  if (t == "ushort" || t == "uint16") return load<uint16_t>(bytes, swap);
  if (t == "int" || t == "int32") return load<int32_t>(bytes, swap);
  return load<uint32_t>(bytes, swap);
}

template <typename T>
void append(std::string& out, T value) {
  char buf[sizeof(T)];
  std::memcpy(buf, &value, sizeof(T));
  if (!little_endian_host()) std::reverse(buf, buf + sizeof(T));
  out.append(buf, sizeof(T));
}

}  // namespace

PointCloud read_ply(const std::filesystem::path& path) {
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
  const auto find = [&](const char* name) {
    for (std::size_t i = 0; i < props.size(); ++i)
      if (props[i].name == name) return static_cast<int>(i);
    return -1;
  };
  const int ix = find("x"), iy = find("y"), iz = find("z");
  FSLAM_CHECK(ix >= 0 && iy >= 0 && iz >= 0, file, ": the vertex element lacks an x, y or z property");
  const int ir = find("red"), ig = find("green"), ib = find("blue");
  const bool coloured = ir >= 0 && ig >= 0 && ib >= 0;
  if (coloured) {
    for (int i : {ir, ig, ib}) {
      const std::string& type = props[static_cast<std::size_t>(i)].type;
      FSLAM_CHECK(type == "uchar" || type == "uint8", file, ": colour '", props[static_cast<std::size_t>(i)].name,
                  "' is ", type, " (uchar expected)");
    }
  }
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
  PointCloud cloud;
  cloud.points.reserve(vertices);
  if (coloured) cloud.colours.reserve(vertices);
  std::vector<double> values(props.size());
  const bool swap = !ascii && (format == "binary_little_endian") != little_endian_host();
  std::vector<char> record(stride);
  const auto at = [&](int i) { return values[static_cast<std::size_t>(i)]; };
  for (std::size_t v = 0; v < vertices; ++v) {
    if (ascii) {
      FSLAM_CHECK(static_cast<bool>(std::getline(in, line)), file, ": ", vertices, " vertices announced, ", v,
                  " found");
      ++number;
      std::istringstream words(line);
      for (std::size_t i = 0; i < props.size(); ++i) {
        FSLAM_CHECK(static_cast<bool>(words >> values[i]), file, ":", number, ": vertex ", v, " has too few values");
      }
    } else {
      in.read(record.data(), static_cast<std::streamsize>(stride));
      FSLAM_CHECK(in.gcount() == static_cast<std::streamsize>(stride), file, ": ", vertices,
                  " vertices announced, the data ends at vertex ", v);
      std::size_t offset = 0;
      for (std::size_t i = 0; i < props.size(); ++i) {
        values[i] = decode(record.data() + offset, props[i].type, swap);
        offset += static_cast<std::size_t>(props[i].size);
      }
    }
    cloud.points.emplace_back(at(ix), at(iy), at(iz));
    FSLAM_CHECK(cloud.points.back().allFinite(), file, ": vertex ", v, " is not finite");
    if (coloured) {
      for (int i : {ir, ig, ib}) {
        FSLAM_CHECK(at(i) >= 0 && at(i) <= 255 && at(i) == std::floor(at(i)), file, ": vertex ", v, " colour '",
                    props[static_cast<std::size_t>(i)].name, "' is ", at(i), " (0 ... 255 expected)");
      }
      cloud.colours.push_back(
          {static_cast<uint8_t>(at(ir)), static_cast<uint8_t>(at(ig)), static_cast<uint8_t>(at(ib))});
    }
  }
  return cloud;
}

void write_ply(const std::filesystem::path& path, const PointCloud& cloud, PlyEncoding encoding, PlyScalar scalar) {
  const std::size_t count = cloud.points.size();
  const bool with_colour = cloud.has_colours();
  FSLAM_CHECK(!with_colour || cloud.colours.size() == count, "write_ply ", path.string(), ": ", count, " points but ",
              cloud.colours.size(), " colours");
  const bool ascii = encoding == PlyEncoding::kAscii;
  const bool as_double = scalar == PlyScalar::kDouble;
  for (std::size_t v = 0; v < count; ++v) {
    const bool finite = as_double ? cloud.points[v].allFinite() : cloud.points[v].cast<float>().allFinite();
    FSLAM_CHECK(finite, "write_ply ", path.string(), ": vertex ", v, " is not finite", as_double ? "" : " as float");
  }
  const char* type = as_double ? "double" : "float";
  std::string out = "ply\nformat ";
  out += ascii ? "ascii" : "binary_little_endian";
  out += " 1.0\ncomment written by fslam\nelement vertex " + std::to_string(count) + "\n";
  for (const char* axis : {"x", "y", "z"}) out += std::string("property ") + type + " " + axis + "\n";
  if (with_colour) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "end_header\n";
  if (ascii) {
    char line[160];
    for (std::size_t v = 0; v < count; ++v) {
      const Eigen::Vector3d& p = cloud.points[v];
      int n = as_double
                  ? std::snprintf(line, sizeof(line), "%.17g %.17g %.17g", p.x(), p.y(), p.z())
                  : std::snprintf(line, sizeof(line), "%.9g %.9g %.9g", static_cast<double>(static_cast<float>(p.x())),
                                  static_cast<double>(static_cast<float>(p.y())),
                                  static_cast<double>(static_cast<float>(p.z())));
      if (with_colour) {
        const auto& c = cloud.colours[v];
        n += std::snprintf(line + n, sizeof(line) - static_cast<std::size_t>(n), " %u %u %u", c[0], c[1], c[2]);
      }
      out.append(line, static_cast<std::size_t>(n));
      out += '\n';
    }
  } else {
    out.reserve(out.size() + count * ((as_double ? 24 : 12) + (with_colour ? 3 : 0)));
    for (std::size_t v = 0; v < count; ++v) {
      for (int k = 0; k < 3; ++k) {
        if (as_double) {
          append(out, cloud.points[v][k]);
        } else {
          append(out, static_cast<float>(cloud.points[v][k]));
        }
      }
      if (with_colour) out.append(reinterpret_cast<const char*>(cloud.colours[v].data()), 3);
    }
  }
  base::write_file_atomic(path, out);
}

}  // namespace fslam::base
