#include "test_support.h"

#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>
#include <vector>

#include "fslam/util/check.h"

namespace fslam::testing {

at::Tensor numeric_jacobian(const TensorFunction& f, const at::Tensor& x, double step) {
  const at::Tensor base = x.detach().to(at::kDouble).clone();
  const int64_t n_in = base.numel();
  const int64_t n_out = f(base).numel();
  at::Tensor jacobian = at::zeros({n_out, n_in}, base.options());
  for (int64_t k = 0; k < n_in; ++k) {
    // Perturb fresh clones: in-place edits of a shared tensor would corrupt tensors saved by autograd.
    at::Tensor plus = base.clone(), minus = base.clone();
    plus.view(-1)[k] += step;
    minus.view(-1)[k] -= step;
    jacobian.select(1, k).copy_((f(plus).reshape(-1).to(at::kDouble) - f(minus).reshape(-1).to(at::kDouble)) /
                                (2 * step));
  }
  return jacobian;
}

at::Tensor autograd_jacobian(const TensorFunction& f, const at::Tensor& x) {
  const at::Tensor input = x.detach().clone().set_requires_grad(true);
  const at::Tensor output = f(input).reshape(-1);
  at::Tensor jacobian = at::zeros({output.numel(), input.numel()}, input.options().dtype(at::kDouble));
  for (int64_t k = 0; k < output.numel(); ++k) {
    const auto grads = torch::autograd::grad({output[k]}, {input}, {}, /*retain_graph=*/true,
                                             /*create_graph=*/false, /*allow_unused=*/true);
    if (grads[0].defined()) jacobian[k].copy_(grads[0].reshape(-1));
  }
  return jacobian;
}

double relative_error(const at::Tensor& a, const at::Tensor& b, double floor) {
  const at::Tensor ad = a.to(at::kDouble), bd = b.to(at::kDouble);
  const double scale = std::max(bd.abs().max().item<double>(), floor);
  return (ad - bd).abs().max().item<double>() / scale;
}

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

std::filesystem::path shared_data_dir() {
  if (const char* shared = std::getenv("FSLAM_SHARED_DIR")) return std::filesystem::path(shared) / "data";
  const char* source = std::getenv("FSLAM_SOURCE_DIR");
  const std::filesystem::path root = source ? std::filesystem::path(source) : std::filesystem::current_path();
  return root.parent_path() / "shared" / "data";
}

namespace {

// Removes the directories a test made with make_temp_dir when that test ends without failing; a failed test's
// directories stay for debugging.
class TempDirCleaner : public ::testing::EmptyTestEventListener {
 public:
  void add(std::filesystem::path dir) { dirs_.push_back(std::move(dir)); }
  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (!info.result()->Failed()) {
      for (const std::filesystem::path& dir : dirs_) {
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
      }
    }
    dirs_.clear();
  }

 private:
  std::vector<std::filesystem::path> dirs_;
};

TempDirCleaner& temp_dir_cleaner() {
  static TempDirCleaner* cleaner = [] {
    auto* listener = new TempDirCleaner;  // owned by gtest's listener list
    ::testing::UnitTest::GetInstance()->listeners().Append(listener);
    return listener;
  }();
  return *cleaner;
}

}  // namespace

std::filesystem::path make_temp_dir(const std::string& name) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string tag = name;
  if (info != nullptr) tag += std::string("_") + info->test_suite_name() + "_" + info->name();
  for (char& c : tag) {
    if (c == '/') c = '_';
  }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("fslam_test_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Inside a test it is that test's alone; made by a suite's set-up it serves several tests and stays.
  if (info != nullptr) temp_dir_cleaner().add(dir);
  return dir;
}

}  // namespace fslam::testing
