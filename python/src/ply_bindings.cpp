// read_ply / write_ply (fslam/base/ply.h): point clouds as numpy arrays, e.g. a run's cloud.ply.
#include <pybind11/numpy.h>

#include <algorithm>
#include <cstring>
#include <string>

#include "bindings.h"
#include "fslam/base/ply.h"
#include "fslam/util/check.h"

namespace fslam::python {
namespace {

using Points = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Colours = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>;

py::tuple read_ply(const py::object& path) {
  const base::PointCloud cloud = base::read_ply(path_string(path));
  const auto count = static_cast<py::ssize_t>(cloud.points.size());
  Points points({count, py::ssize_t{3}});
  double* p = points.mutable_data();
  for (py::ssize_t v = 0; v < count; ++v) std::copy_n(cloud.points[v].data(), 3, p + 3 * v);
  if (!cloud.has_colours()) return py::make_tuple(points, py::none());
  Colours colours({count, py::ssize_t{3}});
  std::memcpy(colours.mutable_data(), cloud.colours.data(), static_cast<std::size_t>(3 * count));
  return py::make_tuple(points, colours);
}

void write_ply(const py::object& path, const Points& points, const py::object& colours, bool ascii,
               bool double_precision) {
  FSLAM_CHECK(points.ndim() == 2 && points.shape(1) == 3, "write_ply: points must be [N, 3], got ", points.ndim(),
              " dimensions");
  base::PointCloud cloud;
  const py::ssize_t count = points.shape(0);
  cloud.points.resize(static_cast<std::size_t>(count));
  for (py::ssize_t v = 0; v < count; ++v) cloud.points[v] = Eigen::Vector3d(points.data(v, 0));
  if (!colours.is_none()) {
    // uint8 only: a cast from a wider integer type would wrap values above 255 silently.
    const py::array rgb = py::array::ensure(colours);
    FSLAM_CHECK(rgb && rgb.dtype().is(py::dtype::of<uint8_t>()) && rgb.ndim() == 2 && rgb.shape(0) == count &&
                    rgb.shape(1) == 3,
                "write_ply: colours must be a uint8 array [", count, ", 3] (one per point) or None");
    const Colours contiguous = rgb.cast<Colours>();
    cloud.colours.resize(static_cast<std::size_t>(count));
    std::memcpy(cloud.colours.data(), contiguous.data(), static_cast<std::size_t>(3 * count));
  }
  base::write_ply(path_string(path), cloud, ascii ? base::PlyEncoding::kAscii : base::PlyEncoding::kBinaryLittleEndian,
                  double_precision ? base::PlyScalar::kDouble : base::PlyScalar::kFloat);
}

}  // namespace

void bind_ply(py::module_& m) {
  m.def("read_ply", &read_ply, py::arg("path"),
        "Reads a PLY point cloud (ASCII or binary, any vertex properties; fslam slam's cloud.ply): returns (points "
        "[N, 3] float64, colours [N, 3] uint8 or None when the file has no red, green, blue). Raises fslam.Error "
        "naming the file.");
  m.def("write_ply", &write_ply, py::arg("path"), py::arg("points"), py::arg("colours") = py::none(),
        py::arg("ascii") = false, py::arg("double_precision") = false,
        "Writes points [N, 3] (and colours [N, 3] uint8) as a PLY file, atomically: binary little endian float x y "
        "z by default (what COLMAP and Open3D read), ascii=True for text, double_precision=True for float64 "
        "positions. Raises fslam.Error for wrong shapes or a non-finite point.");
}

}  // namespace fslam::python
