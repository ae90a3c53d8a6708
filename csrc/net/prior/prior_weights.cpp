#include "fslam/net/prior/prior_weights.h"

#include <caffe2/serialize/inline_container.h>
#include <torch/csrc/jit/serialization/import_read.h>

#include <fstream>
#include <set>

#include "fslam/net/prior/prior_branch.h"
#include "fslam/util/check.h"

namespace fslam::net::prior {

std::map<std::string, at::Tensor> read_prior_weights(const std::filesystem::path& path) {
  FSLAM_CHECK(std::ifstream(path, std::ios::binary).good(), "prior weights: cannot open '", path.string(), "'");
  c10::IValue value;
  try {
    // What torch::jit::pickle_load does, but reading the zip from the file: pickle_load's in-memory reader does not
    // bound its reads, and a central directory placed beyond the data overflows the buffer (found by tests/fuzz,
    // prior_weights); the file reader returns short reads, which miniz rejects.
    caffe2::serialize::PyTorchStreamReader reader(path.string());
    value = torch::jit::readArchiveAndTensors("data", "", "", std::nullopt, std::nullopt, std::nullopt, reader);
  } catch (const std::exception& e) {
    throw Error(::fslam::detail::concat(
        "prior weights: '", path.string(),
        "' is not a readable torch.save archive (truncated or wrong file?): ", std::string(e.what()).substr(0, 300)));
  }
  FSLAM_CHECK(value.isGenericDict(), "prior weights: '", path.string(), "' does not hold a dict");
  std::map<std::string, at::Tensor> out;
  std::string format;
  for (const auto& item : value.toGenericDict()) {
    FSLAM_CHECK(item.key().isString(), "prior weights: '", path.string(), "' has a non-string key");
    const std::string name = item.key().toStringRef();
    if (name == "__format__") {
      FSLAM_CHECK(item.value().isString(), "prior weights: '", path.string(), "': __format__ is not a string");
      format = item.value().toStringRef();
      continue;
    }
    FSLAM_CHECK(item.value().isTensor(), "prior weights: '", path.string(), "': entry '", name, "' is not a tensor");
    out.emplace(name, item.value().toTensor());
  }
  FSLAM_CHECK(format == kPriorWeightFormat, "prior weights: '", path.string(), "' has format '", format,
              "', expected '", kPriorWeightFormat,
              "' (convert the official checkpoint with "
              "tools/convert_foundationstereo.py)");
  return out;
}

void load_prior_weights(PriorBranch& branch, const std::map<std::string, at::Tensor>& weights) {
  at::NoGradGuard no_grad;
  std::vector<std::pair<std::string, at::Tensor>> entries;
  for (const auto& p : branch.named_parameters()) entries.emplace_back(p.key(), p.value());
  for (const auto& b : branch.named_buffers()) entries.emplace_back(b.key(), b.value());
  std::set<const void*> filled;  // tensors already written (aliases share their TensorImpl)
  std::set<std::string> known;
  for (auto& [name, target] : entries) {
    known.insert(name);
    if (filled.count(target.unsafeGetTensorImpl()) != 0) continue;
    auto it = weights.find(name);
    FSLAM_CHECK(it != weights.end(), "prior weights: missing entry '", name, "'");
    const at::Tensor& src = it->second;
    FSLAM_CHECK(src.sizes() == target.sizes(), "prior weights: entry '", name, "' has shape ", src.sizes(),
                ", expected ", target.sizes());
    target.copy_(src);
    filled.insert(target.unsafeGetTensorImpl());
  }
  for (const auto& [name, tensor] : weights) {
    if (known.count(name) != 0) continue;
    const bool optional = name.rfind("cam.", 0) == 0 || name.rfind("sam.", 0) == 0;
    FSLAM_CHECK(optional && !branch.options().attention, "prior weights: unexpected entry '", name, "'");
  }
}

void load_prior_weights(PriorBranch& branch, const std::filesystem::path& path) {
  load_prior_weights(branch, read_prior_weights(path));
}

}  // namespace fslam::net::prior
