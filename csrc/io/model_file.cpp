#include "fslam/io/model_file.h"

#include <ATen/ATen.h>
#include <ATen/core/Dict.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>
#include <torch/utils.h>

#include <cstring>
#include <ctime>
#include <map>
#include <set>

#include "fslam/base/fnv1a.h"
#include "fslam/io/archive_file.h"
#include "fslam/io/model_config.h"
#include "fslam/io/training_checkpoint.h"
#include "fslam/util/check.h"

namespace fslam::io {
namespace {

using NamedTensors = std::map<std::string, at::Tensor>;

std::string quoted(const std::filesystem::path& path) {
  return "'" + path.string() + "'";
}

std::string first_line(const std::string& text) {
  return text.substr(0, text.find('\n'));
}

const char* dtype_name(bool half) {
  return half ? "float16" : "float32";
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

// Model files written before fslam had one FNV-1a (base/fnv1a.h) hashed from this basis, the standard one with its
// last digit lost; their digests are still accepted (format version 1 carries both).
constexpr uint64_t kLegacyDigestBasis = 1469598103934665603ULL;

// 64-bit FNV-1a over every entry's name, dtype, shape and bytes, in name order.
int64_t weights_digest(const NamedTensors& weights, uint64_t basis = base::kFnv1aOffsetBasis) {
  uint64_t hash = basis;
  const auto mix = [&hash](const void* data, size_t size) { hash = base::fnv1a_bytes(data, size, hash); };
  for (const auto& [name, tensor] : weights) {
    mix(name.data(), name.size());
    const auto dtype = static_cast<int8_t>(tensor.scalar_type());
    mix(&dtype, 1);
    for (const int64_t size : tensor.sizes()) mix(&size, sizeof(size));
    const at::Tensor bytes = tensor.cpu().contiguous();
    mix(bytes.data_ptr(), bytes.numel() * bytes.element_size());
  }
  int64_t digest;
  std::memcpy(&digest, &hash, sizeof(digest));
  return digest;
}

// Every parameter and buffer of the network under its dotted name.
NamedTensors model_tensors(const net::HybridFlowNet& model) {
  NamedTensors tensors;
  for (const auto& item : model->named_parameters()) tensors.emplace(item.key(), item.value());
  for (const auto& item : model->named_buffers()) tensors.emplace(item.key(), item.value());
  return tensors;
}

torch::serialize::InputArchive open_archive(const std::filesystem::path& path) {
  FSLAM_CHECK(std::filesystem::exists(path), "model file ", quoted(path), " does not exist");
  FSLAM_CHECK(std::filesystem::is_regular_file(path), "model file ", quoted(path), " is not a regular file");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string(), c10::Device(c10::kCPU));  // a checkpoint written on CUDA reads anywhere
  } catch (const c10::Error& error) {
    throw Error("cannot read model file " + quoted(path) + ": not a torch archive, or truncated or corrupted (" +
                first_line(error.what_without_backtrace()) + ")");
  } catch (const std::exception& error) {
    throw Error("cannot read model file " + quoted(path) + ": " + first_line(error.what()));
  }
  return archive;
}

c10::IValue read_entry(torch::serialize::InputArchive& archive, const std::string& key,
                       const std::filesystem::path& path) {
  c10::IValue value;
  try {
    FSLAM_CHECK(archive.try_read(key, value), "model file ", quoted(path), " has no '", key, "' entry");
  } catch (const c10::Error& error) {
    throw Error("model file " + quoted(path) + ": cannot read its '" + key +
                "' entry (corrupted?): " + first_line(error.what_without_backtrace()));
  }
  return value;
}

std::string read_string(torch::serialize::InputArchive& archive, const std::string& key,
                        const std::filesystem::path& path) {
  const c10::IValue value = read_entry(archive, key, path);
  FSLAM_CHECK(value.isString(), "model file ", quoted(path), ": entry '", key, "' is not a string");
  return value.toStringRef();
}

int64_t read_int(torch::serialize::InputArchive& archive, const std::string& key, const std::filesystem::path& path) {
  const c10::IValue value = read_entry(archive, key, path);
  FSLAM_CHECK(value.isInt(), "model file ", quoted(path), ": entry '", key, "' is not an integer");
  return value.toInt();
}

// The tensors of a module archive (Module::save: parameters and buffers by name, children as nested archives).
void flatten_module_archive(torch::serialize::InputArchive& archive, const std::string& prefix, NamedTensors& out) {
  for (const std::string& key : archive.keys()) {
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    at::Tensor tensor;
    if (archive.try_read(key, tensor)) {
      out.emplace(name, tensor);
      continue;
    }
    torch::serialize::InputArchive child;
    if (archive.try_read(key, child)) flatten_module_archive(child, name, out);
  }
}

// Copies `weights` into the network; every parameter and buffer must be present with its shape, and nothing else.
void copy_weights(net::HybridFlowNet& model, const NamedTensors& weights, const std::filesystem::path& path) {
  const std::string prior = net::prior_kind_name(model->options().prior);
  torch::NoGradGuard no_grad;
  std::set<std::string> used;
  for (auto& [name, target] : model_tensors(model)) {
    const auto found = weights.find(name);
    FSLAM_CHECK(found != weights.end(), "model file ", quoted(path), " lacks the weight '", name,
                "' that its config (prior ", prior, ") needs: weights and config do not match");
    const at::Tensor& source = found->second;
    FSLAM_CHECK(source.sizes() == target.sizes(), "model file ", quoted(path), ": weight '", name, "' has shape ",
                source.sizes(), ", its config (prior ", prior, ") builds ", target.sizes());
    target.copy_(source.to(target.scalar_type()));
    used.insert(name);
  }
  for (const auto& [name, source] : weights) {
    FSLAM_CHECK(used.count(name) == 1, "model file ", quoted(path), " has the weight '", name,
                "' that its config (prior ", prior, ") does not build: weights and config do not match");
  }
}

// Moves the network to `device` and its floating-point tensors to `dtype` (integer buffers keep their type).
void place(net::HybridFlowNet& model, const c10::Device& device, c10::ScalarType dtype) {
  FSLAM_CHECK(dtype == c10::kFloat || dtype == c10::kHalf || dtype == c10::kBFloat16,
              "load_inference_model: dtype must be float32, float16 or bfloat16, got ", dtype);
  torch::NoGradGuard no_grad;
  for (auto& [name, tensor] : model_tensors(model)) {
    tensor.set_data(tensor.is_floating_point() ? tensor.to(device, dtype) : tensor.to(device));
  }
}

LoadedModel finish(net::HybridFlowNetOptions options, const NamedTensors& weights, ModelMetadata metadata,
                   const std::filesystem::path& path, const c10::Device& device, c10::ScalarType dtype) {
  LoadedModel loaded;
  loaded.options = options;
  loaded.config_yaml = model_config_yaml(options);
  loaded.metadata = std::move(metadata);
  loaded.model = net::HybridFlowNet(options);
  copy_weights(loaded.model, weights, path);
  place(loaded.model, device, dtype);
  loaded.model->eval();
  for (const at::Tensor& parameter : loaded.model->parameters()) loaded.parameter_count += parameter.numel();
  return loaded;
}

LoadedModel load_exported(torch::serialize::InputArchive& archive, const std::filesystem::path& path,
                          const c10::Device& device, c10::ScalarType dtype) {
  const int64_t version = read_int(archive, "format_version", path);
  FSLAM_CHECK(version == kModelFileVersion, "model file ", quoted(path), " has format version ", version,
              ", this fslam reads version ", kModelFileVersion);
  ModelMetadata metadata;
  metadata.kind = ModelFileKind::kExported;
  metadata.format_version = version;
  metadata.step = read_int(archive, "step", path);
  metadata.source_checkpoint = read_string(archive, "source_checkpoint", path);
  metadata.project_version = read_string(archive, "project_version", path);
  metadata.created_utc = read_string(archive, "created_utc", path);
  metadata.storage_dtype = read_string(archive, "storage_dtype", path);
  const net::HybridFlowNetOptions options =
      model_options_from_yaml(read_string(archive, "config", path), "the config stored in " + quoted(path));

  const c10::IValue stored = read_entry(archive, "weights", path);
  FSLAM_CHECK(stored.isGenericDict(), "model file ", quoted(path), ": entry 'weights' is not a dict of tensors");
  NamedTensors weights;
  for (const auto& item : stored.toGenericDict()) {
    FSLAM_CHECK(item.key().isString() && item.value().isTensor(), "model file ", quoted(path),
                ": entry 'weights' is not a dict of tensors");
    weights.emplace(item.key().toStringRef(), item.value().toTensor());
  }
  const int64_t stored_digest = read_int(archive, "weights_digest", path);
  FSLAM_CHECK(weights_digest(weights) == stored_digest || weights_digest(weights, kLegacyDigestBasis) == stored_digest,
              "model file ", quoted(path), " is corrupted: its weights do not match their stored digest");
  return finish(options, weights, std::move(metadata), path, device, dtype);
}

LoadedModel load_training_checkpoint(torch::serialize::InputArchive& archive, const std::filesystem::path& path,
                                     const c10::Device& device, c10::ScalarType dtype) {
  const TrainingCheckpointHeader header = read_training_checkpoint_header(archive, path);
  ModelMetadata metadata;
  metadata.kind = ModelFileKind::kTrainingCheckpoint;
  metadata.format_version = kTrainingCheckpointVersion;
  metadata.step = header.step;
  metadata.source_checkpoint = std::filesystem::absolute(path).string();
  const net::HybridFlowNetOptions options =
      model_options_from_yaml(header.config_yaml, "the config stored in " + quoted(path));
  FSLAM_CHECK(header.prior == net::prior_kind_name(options.prior), "training checkpoint ", quoted(path),
              " was trained with prior '", header.prior, "' but its config says '", net::prior_kind_name(options.prior),
              "'");
  torch::serialize::InputArchive model_archive = read_training_checkpoint_model(archive, path);
  NamedTensors weights;
  try {
    flatten_module_archive(model_archive, "", weights);
  } catch (const c10::Error& error) {
    throw Error("training checkpoint " + quoted(path) +
                ": cannot read its model weights (corrupted?): " + first_line(error.what_without_backtrace()));
  }
  return finish(options, weights, std::move(metadata), path, device, dtype);
}

}  // namespace

LoadedModel load_inference_model(const std::filesystem::path& path, const c10::Device& device, c10::ScalarType dtype) {
  torch::serialize::InputArchive archive = open_archive(path);
  c10::IValue format;
  if (archive.try_read("format", format)) {
    FSLAM_CHECK(format.isString() && format.toStringRef() == kModelFileFormat, "model file ", quoted(path),
                " has format '", format.isString() ? format.toStringRef() : format.tagKind(), "', expected '",
                kModelFileFormat, "'");
    return load_exported(archive, path, device, dtype);
  }
  c10::IValue version;
  FSLAM_CHECK(archive.try_read("format_version", version) && version.isInt(), "model file ", quoted(path),
              " is a torch archive but neither an exported fslam model (no 'format' entry) nor an fslam training "
              "checkpoint (no 'format_version' entry)");
  return load_training_checkpoint(archive, path, device, dtype);
}

void load_weights_into(net::HybridFlowNet& model, const std::filesystem::path& path) {
  const LoadedModel source = load_inference_model(path);
  copy_weights(model, model_tensors(source.model), path);
}

int64_t write_model_file(const std::filesystem::path& path, const net::HybridFlowNet& model,
                         const ModelWriteOptions& options) {
  NamedTensors stored;
  c10::Dict<std::string, at::Tensor> weights;
  for (const auto& [name, tensor] : model_tensors(model)) {
    at::Tensor value = tensor.detach().to(at::kCPU).contiguous();
    if (value.is_floating_point()) value = value.to(options.half ? at::kHalf : at::kFloat);
    stored.emplace(name, value);
    weights.insert(name, value);
  }
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(kModelFileFormat)));
  archive.write("format_version", c10::IValue(kModelFileVersion));
  archive.write("config", c10::IValue(model_config_yaml(model->options())));
  archive.write("weights", c10::IValue(weights));
  archive.write("weights_digest", c10::IValue(weights_digest(stored)));
  archive.write("step", c10::IValue(options.step));
  archive.write("source_checkpoint", c10::IValue(options.source_checkpoint));
  archive.write("project_version", c10::IValue(options.project_version));
  archive.write("created_utc", c10::IValue(utc_now()));
  archive.write("storage_dtype", c10::IValue(std::string(dtype_name(options.half))));
  write_archive_atomic(archive, path);
  return static_cast<int64_t>(std::filesystem::file_size(path));
}

ExportSummary export_model(const std::filesystem::path& input, const std::filesystem::path& output, bool half,
                           const std::string& project_version) {
  const LoadedModel loaded = load_inference_model(input);
  ModelWriteOptions options;
  options.half = half;
  options.step = loaded.metadata.step;
  options.source_checkpoint = loaded.metadata.source_checkpoint;
  options.project_version = project_version;
  ExportSummary summary;
  summary.bytes = write_model_file(output, loaded.model, options);
  summary.parameter_count = loaded.parameter_count;
  summary.storage_dtype = dtype_name(half);
  summary.step = loaded.metadata.step;
  summary.prior = loaded.options.prior;
  return summary;
}

}  // namespace fslam::io
