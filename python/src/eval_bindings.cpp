// fslam.Trajectory, read_trajectory / write_trajectory (fslam/base/trajectory_io.h) and evaluate_traj
// (fslam/eval/trajectory_metrics.h compute_ate: the numbers of `fslam evaluate-traj`).
#include <pybind11/numpy.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "bindings.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/eval/trajectory_metrics.h"
#include "fslam/util/check.h"

namespace fslam::python {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

Array stamps_of(const base::Trajectory& t) {
  Array stamps(static_cast<py::ssize_t>(t.stamps.size()));
  std::copy(t.stamps.begin(), t.stamps.end(), stamps.mutable_data());
  return stamps;
}

// [N, 7] camera→world tx ty tz qx qy qz qw (the TUM file order).
Array poses_of(const base::Trajectory& t) {
  Array poses({static_cast<py::ssize_t>(t.size()), py::ssize_t{7}});
  double* p = poses.mutable_data();
  for (std::size_t i = 0; i < t.size(); ++i, p += 7) {
    const Eigen::Quaterniond& q = t.orientations[i];
    const double row[7] = {t.positions[i].x(), t.positions[i].y(), t.positions[i].z(), q.x(), q.y(), q.z(), q.w()};
    std::copy(row, row + 7, p);
  }
  return poses;
}

base::Trajectory trajectory_from_arrays(const Array& stamps, const Array& poses) {
  FSLAM_CHECK(poses.ndim() == 2 && poses.shape(1) == 7, "poses must be [N, 7] (tx ty tz qx qy qz qw), got ",
              poses.ndim(), " dimensions");
  const auto n = static_cast<std::size_t>(poses.shape(0));
  FSLAM_CHECK(stamps.ndim() == 1 && (stamps.shape(0) == 0 || static_cast<std::size_t>(stamps.shape(0)) == n),
              "timestamps must be [N] (N = ", n, " poses) or empty, got ", stamps.size(), " values");
  base::Trajectory t;
  const double* p = poses.data();
  for (std::size_t i = 0; i < n; ++i, p += 7) {
    const Eigen::Quaterniond q(p[6], p[3], p[4], p[5]);
    FSLAM_CHECK(q.norm() > 0, "poses[", i, "] has a zero quaternion");
    t.push_back(stamps.shape(0) == 0 ? std::nan("") : stamps.data()[i], Eigen::Vector3d(p[0], p[1], p[2]),
                q.normalized());
  }
  if (stamps.shape(0) == 0) t.stamps.clear();
  return t;
}

// A fslam.Trajectory as it is; a path (str or os.PathLike) read with format detection.
base::Trajectory trajectory_argument(const py::handle& object, const std::string& name) {
  if (py::isinstance<base::Trajectory>(object)) return object.cast<base::Trajectory>();
  try {
    return base::read_trajectory(path_string(object));
  } catch (const py::error_already_set&) {
    throw Error(name + " must be a fslam.Trajectory or a path, got " +
                std::string(py::str(py::type::of(object).attr("__name__"))));
  }
}

Array vector_array(const std::vector<double>& values) {
  Array out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

}  // namespace

void bind_eval(py::module_& m) {
  py::class_<base::Trajectory>(m, "Trajectory", "Stamped camera→world poses in float64 (the TUM file convention).")
      .def(py::init(&trajectory_from_arrays), py::arg("timestamps"), py::arg("poses"),
           "timestamps [N] seconds (empty: none, paired by index), poses [N, 7] camera→world "
           "tx ty tz qx qy qz qw (quaternions are normalised).")
      .def_property_readonly("timestamps", &stamps_of, "[N] float64 seconds (empty when the file has none)")
      .def_property_readonly("poses", &poses_of, "[N, 7] float64 camera→world tx ty tz qx qy qz qw")
      .def_readonly("source", &base::Trajectory::source, "the file it was read from ('' when built)")
      .def("__len__", &base::Trajectory::size)
      .def("__repr__", [](const base::Trajectory& t) {
        return "<fslam.Trajectory " + std::to_string(t.size()) + " poses" +
               (t.source.empty() ? std::string() : " from " + t.source) + ">";
      });

  m.def(
      "read_trajectory",
      [](const py::object& path, const std::string& format, bool strict) {
        base::TrajectoryReadOptions options;
        options.format = base::parse_trajectory_format(format);
        options.strict_tum = strict;
        return base::read_trajectory(path_string(path), options);
      },
      py::arg("path"), py::arg("format") = "auto", py::arg("strict") = false,
      "Reads a trajectory file: TUM, EuRoC csv, KITTI or TartanAir (format 'auto' detects it; strict: evo's TUM "
      "rules). Raises fslam.Error naming the file and line of a bad entry.");
  m.def(
      "write_trajectory",
      [](const py::object& path, const base::Trajectory& trajectory, const std::string& format) {
        base::write_trajectory(path_string(path), trajectory, base::parse_trajectory_format(format));
      },
      py::arg("path"), py::arg("trajectory"), py::arg("format") = "tum",
      "Writes a trajectory as read_trajectory reads it back: 'tum' (9-decimal stamps, 17 significant digits; needs "
      "stamps), 'euroc' (csv, integer nanoseconds; needs stamps), 'kitti' (3x4 [R|t]) or 'tartanair' (NED axes).");

  py::class_<eval::AteResult>(m, "AteResult", "The ATE of an associated, aligned pair (as `fslam evaluate-traj`).")
      .def_property_readonly("pairs", [](const eval::AteResult& r) { return r.pairs.size(); })
      .def_property_readonly("alignment", [](const eval::AteResult& r) { return eval::to_string(r.alignment); })
      .def_property_readonly("association", [](const eval::AteResult& r) { return eval::to_string(r.association); })
      .def_property_readonly(
          "scale", [](const eval::AteResult& r) { return r.transform.scale; },
          "Sim(3)/scale alignment's scale (1 otherwise)")
      .def_property_readonly(
          "rotation",
          [](const eval::AteResult& r) {
            Array out({py::ssize_t{3}, py::ssize_t{3}});
            for (int i = 0; i < 3; ++i)
              for (int j = 0; j < 3; ++j) out.mutable_at(i, j) = r.transform.rotation(i, j);
            return out;
          },
          "[3, 3] rotation of the alignment (estimate → reference)")
      .def_property_readonly(
          "translation",
          [](const eval::AteResult& r) {
            return vector_array(
                {r.transform.translation.x(), r.transform.translation.y(), r.transform.translation.z()});
          },
          "[3] translation of the alignment")
      .def_property_readonly(
          "errors", [](const eval::AteResult& r) { return vector_array(r.errors); },
          "[pairs] translation error per pair, metres")
      .def_property_readonly("ref_indices", [](const eval::AteResult& r) { return r.pairs.ref_indices; })
      .def_property_readonly("est_indices", [](const eval::AteResult& r) { return r.pairs.est_indices; })
      .def_property_readonly("rmse", [](const eval::AteResult& r) { return r.stats.rmse; })
      .def_property_readonly("mean", [](const eval::AteResult& r) { return r.stats.mean; })
      .def_property_readonly("median", [](const eval::AteResult& r) { return r.stats.median; })
      .def_property_readonly("std", [](const eval::AteResult& r) { return r.stats.std; })
      .def_property_readonly("min", [](const eval::AteResult& r) { return r.stats.min; })
      .def_property_readonly("max", [](const eval::AteResult& r) { return r.stats.max; })
      .def_property_readonly("sse", [](const eval::AteResult& r) { return r.stats.sse; })
      .def_property_readonly(
          "stats",
          [](const eval::AteResult& r) {
            py::dict stats;
            for (const auto& [name, value] : r.stats.named()) stats[py::str(name)] = value;
            return stats;
          },
          "{'rmse', 'mean', 'median', 'std', 'min', 'max', 'sse'} in metres")
      .def("report", &eval::format_ate_report, "the text `fslam evaluate-traj` prints")
      .def("json", &eval::format_ate_json, "the JSON `fslam evaluate-traj --json` prints")
      .def("__repr__", [](const eval::AteResult& r) {
        return "<fslam.AteResult pairs " + std::to_string(r.pairs.size()) + ", rmse " + std::to_string(r.stats.rmse) +
               " m>";
      });

  m.def(
      "evaluate_traj",
      [](const py::object& ref, const py::object& est, const std::string& align, const std::string& assoc,
         double max_diff, double offset, int n_align) {
        eval::TrajectoryEvalOptions options;
        options.alignment = eval::parse_alignment(align);
        options.association = eval::parse_association_rule(assoc);
        options.max_diff = max_diff;
        options.est_offset = offset;
        options.n_align = n_align;
        return eval::compute_ate(trajectory_argument(ref, "ref"), trajectory_argument(est, "est"), options);
      },
      py::arg("ref"), py::arg("est"), py::arg("align") = "sim3", py::arg("assoc") = "evo", py::arg("max_diff") = -1.0,
      py::arg("offset") = 0.0, py::arg("n_align") = -1,
      "Absolute trajectory error of `est` against `ref` (each a fslam.Trajectory or a path), as `fslam "
      "evaluate-traj`: association (evo: nearest stamp within max_diff, default 0.01 s; tum: one-to-one, 0.02 s; "
      "index pairs when a file has no stamps), alignment none | se3 | sim3 | scale on the associated positions.");
}

}  // namespace fslam::python
