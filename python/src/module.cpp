// The extension module fslam._fslam: fslam::Error becomes fslam.Error (a RuntimeError) with the library's message.
#include "bindings.h"
#include "fslam/util/check.h"

namespace fslam::python {

at::Tensor as_tensor(const py::handle& object, const std::string& name) {
  if (THPVariable_Check(object.ptr())) return THPVariable_Unpack(object.ptr());
  try {
    const py::object tensor = py::module_::import("torch").attr("as_tensor")(object);
    return THPVariable_Unpack(tensor.ptr());
  } catch (const py::error_already_set& error) {
    throw Error(name + " must be a torch.Tensor or an array (numpy), got " +
                std::string(py::str(py::type::of(object).attr("__name__"))) + ": " + error.what());
  }
}

std::string path_string(const py::handle& path) {
  return py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
}

}  // namespace fslam::python

PYBIND11_MODULE(_fslam, m) {
  namespace py = pybind11;
  m.doc() = "fslam: learned monocular dense SLAM (C++/LibTorch), bindings of the library.";
  m.attr("__version__") = FSLAM_VERSION;
  py::register_exception<fslam::Error>(m, "Error", PyExc_RuntimeError);
  fslam::python::bind_eval(m);
  fslam::python::bind_slam(m);
  fslam::python::bind_net(m);
  fslam::python::bind_ply(m);
}
