#include "fslam/eval/coloured_cloud.h"

#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "fslam/io/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace fs = std::filesystem;
namespace {

struct PlyProperty {
  std::string name, type;
  int size = 0;
};

int ply_type_size(const std::string& type) {
  static const std::map<std::string, int> sizes = {{"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},
                                                   {"short", 2}, {"ushort", 2},  {"int16", 2},  {"uint16", 2},
                                                   {"int", 4},   {"uint", 4},    {"int32", 4},  {"uint32", 4},
                                                   {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = sizes.find(type);
  return it == sizes.end() ? 0 : it->second;
}

double decode_little_endian(const char* bytes, const std::string& type) {
  if (type == "float" || type == "float32") {
    float v;
    std::memcpy(&v, bytes, 4);
    return v;
  }
  if (type == "double" || type == "float64") {
    double v;
    std::memcpy(&v, bytes, 8);
    return v;
  }
  if (type == "uchar" || type == "uint8") return static_cast<uint8_t>(bytes[0]);
  return 0;  // other types are only skipped (read_coloured_ply checks the types of x, y, z and the colours)
}

}  // namespace

ColouredCloud read_coloured_ply(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  FSLAM_CHECK(in, "cannot open the point cloud ", path.string());
  std::string line, format;
  std::getline(in, line);
  FSLAM_CHECK(line == "ply", path.string(), ": not a PLY file (first line '", line, "')");
  int64_t vertices = -1;
  bool in_vertex = false;
  std::vector<PlyProperty> properties;
  for (int number = 2; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string keyword;
    fields >> keyword;
    if (keyword == "end_header") break;
    if (keyword == "format") {
      fields >> format;
    } else if (keyword == "element") {
      std::string name;
      int64_t count = 0;
      fields >> name >> count;
      in_vertex = name == "vertex";
      if (in_vertex) vertices = count;
      FSLAM_CHECK(in_vertex || vertices >= 0, path.string(), ":", number, ": elements before 'vertex' are not read");
    } else if (keyword == "property" && in_vertex) {
      PlyProperty p;
      fields >> p.type >> p.name;
      p.size = ply_type_size(p.type);
      FSLAM_CHECK(p.size > 0, path.string(), ":", number, ": unsupported vertex property '", line, "'");
      properties.push_back(p);
    }
  }
  FSLAM_CHECK(format == "binary_little_endian" || format == "ascii", path.string(), ": PLY format '", format,
              "' is not read (binary_little_endian or ascii)");
  FSLAM_CHECK(vertices >= 0, path.string(), ": no vertex element");
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < properties.size(); ++i) index[properties[i].name] = i;
  for (const char* name : {"x", "y", "z"}) {
    FSLAM_CHECK(index.count(name), path.string(), ": vertex property '", name, "' missing");
    const std::string& type = properties[index[name]].type;
    FSLAM_CHECK(type == "float" || type == "float32" || type == "double" || type == "float64", path.string(),
                ": vertex property '", name, "' is ", type, " (float or double expected)");
  }
  const bool coloured = index.count("red") && index.count("green") && index.count("blue");
  if (coloured)
    for (const char* name : {"red", "green", "blue"}) {
      const std::string& type = properties[index[name]].type;
      FSLAM_CHECK(type == "uchar" || type == "uint8", path.string(), ": colour '", name, "' is ", type,
                  " (uchar expected)");
    }
  ColouredCloud cloud;
  cloud.points.reserve(static_cast<std::size_t>(vertices));
  cloud.colours.reserve(static_cast<std::size_t>(vertices));
  std::vector<double> values(properties.size());
  std::size_t stride = 0;
  for (const PlyProperty& p : properties) stride += static_cast<std::size_t>(p.size);
  std::vector<char> record(stride);
  for (int64_t v = 0; v < vertices; ++v) {
    if (format == "ascii") {
      for (double& value : values)
        FSLAM_CHECK(in >> value, path.string(), ": vertex ", v, " of ", vertices, " is missing or malformed");
    } else {
      FSLAM_CHECK(in.read(record.data(), static_cast<std::streamsize>(stride)), path.string(), ": truncated at vertex ",
                  v, " of ", vertices);
      std::size_t offset = 0;
      for (std::size_t i = 0; i < properties.size(); ++i) {
        values[i] = decode_little_endian(record.data() + offset, properties[i].type);
        offset += static_cast<std::size_t>(properties[i].size);
      }
    }
    cloud.points.emplace_back(values[index["x"]], values[index["y"]], values[index["z"]]);
    if (coloured)
      cloud.colours.push_back({static_cast<uint8_t>(values[index["red"]]), static_cast<uint8_t>(values[index["green"]]),
                               static_cast<uint8_t>(values[index["blue"]])});
    else
      cloud.colours.push_back({128, 128, 128});
  }
  return cloud;
}

void write_coloured_ply(const fs::path& path, const ColouredCloud& cloud) {
  FSLAM_CHECK(cloud.points.size() == cloud.colours.size(), "write_coloured_ply ", path.string(), ": ",
              cloud.points.size(), " points but ", cloud.colours.size(), " colours");
  std::ostringstream out;
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << cloud.points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
         "property uchar blue\nend_header\n";
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    out.write(reinterpret_cast<const char*>(cloud.points[i].data()), 3 * sizeof(float));
    out.write(reinterpret_cast<const char*>(cloud.colours[i].data()), 3);
  }
  io::write_file_atomic(path, out.str());
}

}  // namespace fslam::eval
