#include "prior_test_support.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/csrc/jit/serialization/pickle.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <sstream>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::testing {

std::filesystem::path prior_reference_dir() {
  return shared_data_dir().parent_path() / "reference";
}

std::vector<KeyEntry> read_key_list(const std::filesystem::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in.good(), "cannot open ", path.string());
  std::vector<KeyEntry> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    KeyEntry e;
    std::string shape;
    std::getline(fields, e.name, '\t');
    std::getline(fields, e.dtype, '\t');
    std::getline(fields, shape);
    std::istringstream dims(shape);
    std::string d;
    while (std::getline(dims, d, ',')) {
      if (!d.empty()) e.shape.push_back(std::stoll(d));
    }
    out.push_back(e);
  }
  return out;
}

std::map<std::string, std::string> read_aliases(const std::filesystem::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in.good(), "cannot open ", path.string());
  std::map<std::string, std::string> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto tab = line.find('\t');
    out[line.substr(0, tab)] = line.substr(tab + 1);
  }
  return out;
}

std::string weight_category(const std::string& name) {
  static const std::regex norm_weight(
      R"((?:(?:^|\.)(?:norm\d*|norm_xca|bn\d*)\.weight|^feature\.stem\.1\.weight)"
      R"(|^feature\.stages\.\d+\.downsample\.0\.weight|^cnet\.(?:.+\.)?downsample\.1\.weight|^cnet\.down\.1\.weight)$)");
  const std::string last = name.substr(name.rfind('.') + 1);
  if (last == "num_batches_tracked") return "keep";
  if (last == "running_mean") return "running_mean";
  if (last == "running_var") return "running_var";
  if (last == "gamma" || last == "gamma_xca") return "layerscale";
  const std::string xca = "xca.temperature";
  if (name.size() >= xca.size() && name.compare(name.size() - xca.size(), xca.size(), xca) == 0) {
    return "xca_temperature";
  }
  if (last == "pos_embed" || last == "cls_token") return "pos_cls";
  if (std::regex_search(name, norm_weight)) return "norm_weight";
  return "general";
}

at::Tensor weight_rule_values(const std::string& name, at::IntArrayRef shape) {
  int64_t byte_sum = 0;
  for (unsigned char c : name) byte_sum += c;
  const double phase = static_cast<double>(byte_sum % 997) / 100.0;
  const std::string cat = weight_category(name);
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  // Category constants: value = offset + gain·s, or running_var's 1 + 0.5·(1 + s)/2 (kept in that order of
  // operations, as numpy evaluates it).
  const bool running_var = cat == "running_var";
  double offset = 0.0, gain = 0.05;
  if (cat == "layerscale") offset = 0.5;
  if (cat == "xca_temperature" || cat == "norm_weight") offset = 1.0;
  if (cat == "pos_cls") gain = 0.02;
  at::Tensor v = at::empty({n}, at::kDouble);
  double* p = v.data_ptr<double>();
  for (int64_t k = 0; k < n; ++k) {
    double t = 0.7 * static_cast<double>(k);
    t = t + phase;
    const double s = std::sin(t);
    p[k] = running_var ? 1.0 + 0.5 * (1.0 + s) / 2.0 : (offset == 0.0 ? gain * s : offset + gain * s);
  }
  return v.reshape(shape);
}

void fill_by_weight_rule(net::prior::PriorBranch& branch) {
  at::NoGradGuard no_grad;
  std::set<const void*> filled;
  auto fill = [&](const std::string& name, at::Tensor& t) {
    if (!filled.insert(t.unsafeGetTensorImpl()).second) return;  // alias: same tensor as an earlier name
    if (weight_category(name) == "keep") {
      t.zero_();
      return;
    }
    t.copy_(weight_rule_values(name, t.sizes()));
  };
  for (auto& p : branch.named_parameters()) fill(p.key(), p.value());
  for (auto& b : branch.named_buffers()) fill(b.key(), b.value());
}

void fill_well_conditioned(net::prior::PriorBranch& branch, uint64_t seed) {
  at::NoGradGuard no_grad;
  at::Generator gen = at::detail::createCPUGenerator(seed);
  std::set<const void*> filled;
  auto fill = [&](const std::string& name, at::Tensor& t) {
    if (!filled.insert(t.unsafeGetTensorImpl()).second) return;
    const std::string category = weight_category(name);
    const auto cpu = at::TensorOptions().dtype(at::kDouble);
    at::Tensor v;
    if (category == "keep") {
      v = at::zeros(t.sizes(), cpu);
    } else if (category == "pos_cls") {
      v = 0.02 * at::randn(t.sizes(), gen, cpu);
    } else if (category == "layerscale") {
      v = at::full(t.sizes(), 0.1, cpu);
    } else if (category == "running_var" || category == "norm_weight" || category == "xca_temperature") {
      v = at::ones(t.sizes(), cpu);
    } else if (t.dim() >= 2) {
      const double fan_in = static_cast<double>(t.numel() / t.size(0));
      v = std::sqrt(2.0 / fan_in) * at::randn(t.sizes(), gen, cpu);
    } else {
      v = at::zeros(t.sizes(), cpu);  // biases, running means
    }
    t.copy_(v);
  };
  for (auto& p : branch.named_parameters()) fill(p.key(), p.value());
  for (auto& b : branch.named_buffers()) fill(b.key(), b.value());
}

std::map<std::string, at::Tensor> load_tensor_dict(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  FSLAM_CHECK(in.good(), "cannot open ", path.string());
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const c10::IValue value = torch::jit::pickle_load(bytes);
  std::map<std::string, at::Tensor> out;
  for (const auto& item : value.toGenericDict()) {
    if (item.value().isTensor()) out.emplace(item.key().toStringRef(), item.value().toTensor());
  }
  return out;
}

std::string project_python() {
  std::string python;
  if (const char* env = std::getenv("FSLAM_PYTHON")) {
    python = env;
  } else if (const char* home = std::getenv("HOME")) {
    python = std::string(home) + "/.cache/fslam/venv/bin/python";
  }
  if (python.empty() || !std::filesystem::exists(python)) return "";
  return python;
}

}  // namespace fslam::testing
