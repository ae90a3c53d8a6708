// The prior branch's parameter names, shapes and counts against the official FoundationStereo (ViT-S) checkpoint's
// key list (../shared/reference/foundationstereo_vits_keys.txt), and the weight rule against its checksums.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "fslam/net/prior/prior_branch.h"
#include "prior_test_support.h"

namespace fslam {
namespace {

using net::prior::PriorBranch;
using net::prior::PriorBranchOptions;

std::map<std::string, std::vector<int64_t>> module_entries(const torch::nn::Module& m) {
  std::map<std::string, std::vector<int64_t>> out;
  for (const auto& p : m.named_parameters()) out[p.key()] = p.value().sizes().vec();
  for (const auto& b : m.named_buffers()) out[b.key()] = b.value().sizes().vec();
  return out;
}

// Elements of distinct tensors (aliases, which share a TensorImpl, counted once).
int64_t unique_numel(const std::vector<at::Tensor>& tensors) {
  std::set<const void*> seen;
  int64_t n = 0;
  for (const auto& t : tensors) {
    if (seen.insert(t.unsafeGetTensorImpl()).second) n += t.numel();
  }
  return n;
}

TEST(PriorKeys, NamesAndShapesEqualTheOfficialList) {
  FSLAM_SKIP_WITHOUT_PRIOR_REFERENCE();
  const auto ref = testing::prior_reference_dir();
  const auto keys = testing::read_key_list(ref / "foundationstereo_vits_keys.txt");
  const auto aliases = testing::read_aliases(ref / "foundationstereo_vits_key_aliases.txt");
  ASSERT_EQ(keys.size(), 751u);
  ASSERT_EQ(aliases.size(), 20u);
  PriorBranchOptions with_attention;
  with_attention.attention = true;
  PriorBranch branch(with_attention);
  const auto ours = module_entries(branch);
  std::set<std::string> listed;
  for (const auto& k : keys) {
    listed.insert(k.name);
    auto it = ours.find(k.name);
    ASSERT_NE(it, ours.end()) << "missing in the C++ module: " << k.name;
    EXPECT_EQ(it->second, k.shape) << k.name;
  }
  for (const auto& [name, shape] : ours) EXPECT_TRUE(listed.count(name)) << "not in the official list: " << name;
  EXPECT_EQ(ours.size(), keys.size());

  // Aliases are the same tensor as their canonical entry, as in the checkpoint.
  std::map<std::string, at::Tensor> tensors;
  for (const auto& p : branch.named_parameters()) tensors[p.key()] = p.value();
  for (const auto& b : branch.named_buffers()) tensors[b.key()] = b.value();
  for (const auto& [alias, canonical] : aliases) {
    ASSERT_TRUE(tensors.count(alias) && tensors.count(canonical)) << alias;
    EXPECT_TRUE(tensors[alias].is_same(tensors[canonical])) << alias << " is not " << canonical;
  }

  // Without attention only feature.* and cnet.* exist.
  const auto plain = module_entries(PriorBranch());
  for (const auto& [name, shape] : plain) {
    EXPECT_TRUE(name.rfind("feature.", 0) == 0 || name.rfind("cnet.", 0) == 0) << name;
  }
  EXPECT_EQ(plain.size() + 3, ours.size());
}

TEST(PriorKeys, ParameterCounts) {
  PriorBranchOptions with_attention;
  with_attention.attention = true;
  PriorBranch branch(with_attention);
  EXPECT_EQ(unique_numel(branch.feature_net().parameters()), 34893961);
  EXPECT_EQ(unique_numel(branch.feature_net().buffers()), 0);
  EXPECT_EQ(unique_numel(branch.context_net().parameters()), 4768800);
  EXPECT_EQ(unique_numel(branch.context_net().buffers()), 8548);
  EXPECT_EQ(unique_numel(branch.named_children()["cam"]->parameters()), 2048);
  EXPECT_EQ(unique_numel(branch.named_children()["sam"]->parameters()), 98);
}

TEST(PriorKeys, WeightRuleMatchesTheChecksums) {
  FSLAM_SKIP_WITHOUT_PRIOR_REFERENCE();
  const auto ref = testing::prior_reference_dir();
  // Categories against the reference's own assignment.
  std::ifstream cats(ref / "parity" / "categories.txt");
  ASSERT_TRUE(cats.good());
  std::string line;
  int checked = 0;
  while (std::getline(cats, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    std::string name, cat;
    std::getline(f, name, '\t');
    std::getline(f, cat, '\t');
    cat = cat.substr(0, cat.find(' '));
    EXPECT_EQ(testing::weight_category(name), cat) << name;
    ++checked;
  }
  EXPECT_EQ(checked, 751);

  PriorBranchOptions with_attention;
  with_attention.attention = true;
  PriorBranch branch(with_attention);
  testing::fill_by_weight_rule(branch);
  std::map<std::string, at::Tensor> tensors;
  for (const auto& p : branch.named_parameters()) tensors[p.key()] = p.value();
  for (const auto& b : branch.named_buffers()) tensors[b.key()] = b.value();
  std::ifstream sums(ref / "parity" / "weights_checksums.txt");
  ASSERT_TRUE(sums.good());
  checked = 0;
  while (std::getline(sums, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    std::string name;
    double sum, abs_sum, first, last;
    f >> name >> sum >> abs_sum >> first >> last;
    ASSERT_TRUE(tensors.count(name)) << name;
    const at::Tensor v = tensors[name].to(at::kDouble).flatten();
    const double s = v.sum().item<double>(), a = v.abs().sum().item<double>();
    // The file prints 11 significant digits for the sums and 10 for the values.
    EXPECT_NEAR(s, sum, 1e-9 * std::max(1.0, a)) << name;
    EXPECT_NEAR(a, abs_sum, 1e-9 * std::max(1.0, a)) << name;
    if (v.numel() > 0) {
      EXPECT_NEAR(v[0].item<double>(), first, 1e-9 * std::max(1.0, std::abs(first))) << name;
      EXPECT_NEAR(v[-1].item<double>(), last, 1e-9 * std::max(1.0, std::abs(last))) << name;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 751);
}

}  // namespace
}  // namespace fslam
