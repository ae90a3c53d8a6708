// The parts of the extension module fslam._fslam, one function per library area, and the conversions they share.
#pragma once

#include <torch/csrc/autograd/python_variable.h>
#include <torch/csrc/utils/pybind.h>

#include <string>

namespace fslam::python {

namespace py = pybind11;

void bind_eval(py::module_& m);  // trajectories: read, write, ATE (eval_bindings.cpp)
void bind_slam(py::module_& m);  // fslam.Slam (slam_bindings.cpp)
void bind_net(py::module_& m);   // PriorBranch, HybridFlowNet (net_bindings.cpp)
void bind_ply(py::module_& m);   // point clouds: read, write (ply_bindings.cpp)

// A torch.Tensor as it is, anything else through torch.as_tensor (a numpy array shares its memory). `name` names
// the argument in the error when the object is not array-like.
at::Tensor as_tensor(const py::handle& object, const std::string& name);

// A str or os.PathLike (pathlib.Path) as the path text, through os.fspath.
std::string path_string(const py::handle& path);

}  // namespace fslam::python
