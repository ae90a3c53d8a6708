// Test helpers for the prior branch: the parity goldens' deterministic weight rule and the reference file paths.
#pragma once

#include <ATen/ATen.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "fslam/net/prior/prior_branch.h"

namespace fslam::testing {

// ../shared/reference (FoundationStereo key list, aliases, parity goldens).
std::filesystem::path prior_reference_dir();

// Skips the current test (reported as skipped, never passed) when the shared reference files are not there.
#define FSLAM_SKIP_WITHOUT_PRIOR_REFERENCE()                                   \
  if (!std::filesystem::is_directory(::fslam::testing::prior_reference_dir())) \
  GTEST_SKIP() << "no reference files at " << ::fslam::testing::prior_reference_dir().string()

struct KeyEntry {
  std::string name, dtype;
  std::vector<int64_t> shape;
};
// foundationstereo_vits_keys.txt: name<TAB>dtype<TAB>shape.
std::vector<KeyEntry> read_key_list(const std::filesystem::path& path);
// foundationstereo_vits_key_aliases.txt: alias → canonical name.
std::map<std::string, std::string> read_aliases(const std::filesystem::path& path);

// parity/weights_rule.py: the category of an entry ("keep", "running_mean", "running_var", "layerscale",
// "xca_temperature", "pos_cls", "norm_weight", "general") and its values (float64, C order).
std::string weight_category(const std::string& name);
at::Tensor weight_rule_values(const std::string& name, at::IntArrayRef shape);

// Fills every parameter and buffer of `branch` by the rule (aliases through their first name), in its dtype.
void fill_by_weight_rule(net::prior::PriorBranch& branch);

// Fills every parameter and buffer with seeded random values that keep activations of order one through the whole
// branch (He-normal conv/linear weights, unit norm weights and running variances, zero biases and running means,
// layer-scale 0.1, position embedding / class token N(0, 0.02²)): unlike the weight rule, whose ContextNet
// activations reach 1e9, these suit reduced-precision (float16) runs.
void fill_well_conditioned(net::prior::PriorBranch& branch, uint64_t seed);

// torch.save'd dict of tensors → map (via torch::jit::pickle_load).
std::map<std::string, at::Tensor> load_tensor_dict(const std::filesystem::path& path);

// The project's Python with torch ($FSLAM_PYTHON or ~/.cache/fslam/venv/bin/python), "" when absent.
std::string project_python();

}  // namespace fslam::testing
