// model.fslam export and the model loader: exact fp32 round trips against the model a training checkpoint builds,
// the fp16 round trip within its stated tolerance, and clear errors for broken files.
#include "fslam/io/model_file.h"

#include <gtest/gtest.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>
#include <torch/utils.h>

#include <fstream>
#include <random>

#include "fslam/base/fnv1a.h"
#include "fslam/geom/se3.h"
#include "fslam/io/model_config.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::io {
namespace {

// A resolved training config as `fslam train` stores it: other sections are ignored, missing model keys default.
const char* kCheckpointConfig = R"(train:
  steps: 10
model:
  prior: none
  prior_weights: ""
  corr:
    radius: 2
  ba:
    steps: 1
    use_geometry: false
data:
  frames: 3
)";

// The layout of Trainer::save_checkpoint (train/trainer.h), written directly: io is below train.
void write_training_checkpoint(const std::filesystem::path& path, const net::HybridFlowNet& model,
                               const std::string& config, int64_t step, int64_t format_version = 1) {
  torch::serialize::OutputArchive archive, model_archive, optimizer_archive;
  archive.write("format_version", c10::IValue(format_version));
  archive.write("step", c10::IValue(step));
  archive.write("skipped_steps", c10::IValue(int64_t{0}));
  archive.write("loader_position", c10::IValue(int64_t{0}));
  archive.write("config", c10::IValue(config));
  archive.write("prior", c10::IValue(net::prior_kind_name(model->options().prior)));
  model->save(model_archive);
  archive.write("model", model_archive);
  archive.write("optimizer", optimizer_archive);
  archive.save_to(path.string());
}

void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::map<std::string, at::Tensor> tensors_of(const net::HybridFlowNet& model) {
  std::map<std::string, at::Tensor> tensors;
  for (const auto& item : model->named_parameters()) tensors.emplace(item.key(), item.value());
  for (const auto& item : model->named_buffers()) tensors.emplace(item.key(), item.value());
  return tensors;
}

// Three frames at 64×64 (an 8×8 grid), all six edges, and the outputs of encode and one step.
struct Outputs {
  net::FrameFeatures features;
  at::Tensor target, weight, poses, disps;
};

Outputs run_model(net::HybridFlowNet& model) {
  torch::NoGradGuard no_grad;
  at::manual_seed(7);
  const at::Tensor images = at::randint(0, 256, {1, 3, 3, 64, 64}, at::kByte);
  Outputs out;
  out.features = model->encode(images);
  net::GraphState state;
  at::Tensor xi = at::zeros({1, 3, 6});
  xi.select(2, 0).copy_(0.05 * at::arange(3, at::kFloat));
  state.poses = geom::se3::exp(xi);
  state.disps = at::ones({1, 3, 8, 8});
  state.intrinsics = at::tensor({6.0f, 6.0f, 3.5f, 3.5f}).repeat({1, 3, 1});
  state.ii = at::tensor({0, 0, 1, 1, 2, 2}, at::kLong);
  state.jj = at::tensor({1, 2, 0, 2, 0, 1}, at::kLong);
  const corr::CorrBlock correlation(out.features.descriptor, state.ii, state.jj, model->options().corr);
  const net::StepOutput step = model->step(state, correlation, out.features);
  out.target = step.target;
  out.weight = step.weight;
  out.poses = state.poses;
  out.disps = state.disps;
  return out;
}

class ModelFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::make_temp_dir("model_file");
    at::manual_seed(3);
    model_ = net::HybridFlowNet(model_options_from_yaml(kCheckpointConfig, "test config"));
    model_->eval();
    checkpoint_ = dir_ / "step_000042.pt";
    write_training_checkpoint(checkpoint_, model_, kCheckpointConfig, 42);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_, checkpoint_;
  net::HybridFlowNet model_{nullptr};
};

TEST_F(ModelFileTest, ExportLoadsBackBitExactAndRunsLikeTheCheckpoint) {
  const ExportSummary summary = export_model(checkpoint_, dir_ / "model.fslam", false, "9.9.9-test");
  EXPECT_EQ(summary.step, 42);
  EXPECT_EQ(summary.storage_dtype, "float32");
  EXPECT_EQ(summary.bytes, static_cast<int64_t>(std::filesystem::file_size(dir_ / "model.fslam")));
  int64_t parameters = 0;
  for (const at::Tensor& p : model_->parameters()) parameters += p.numel();
  EXPECT_EQ(summary.parameter_count, parameters);
  // Weights only: the file is the parameters' bytes plus a little (no optimiser moments).
  EXPECT_LT(summary.bytes, parameters * 4 * 11 / 10);

  LoadedModel exported = load_inference_model(dir_ / "model.fslam");
  LoadedModel from_checkpoint = load_inference_model(checkpoint_);
  EXPECT_EQ(exported.metadata.kind, ModelFileKind::kExported);
  EXPECT_EQ(from_checkpoint.metadata.kind, ModelFileKind::kTrainingCheckpoint);
  EXPECT_EQ(exported.metadata.step, 42);
  EXPECT_EQ(exported.metadata.project_version, "9.9.9-test");
  EXPECT_EQ(exported.metadata.source_checkpoint, std::filesystem::absolute(checkpoint_).string());
  EXPECT_EQ(exported.metadata.storage_dtype, "float32");
  EXPECT_EQ(exported.metadata.created_utc.size(), 20u);  // 2026-12-12T19:30:00Z
  EXPECT_EQ(exported.options.corr.radius, 2);
  EXPECT_EQ(exported.options.ba.steps, 1);
  EXPECT_FALSE(exported.options.ba.use_geometry);
  EXPECT_EQ(exported.config_yaml, model_config_yaml(model_->options()));
  EXPECT_FALSE(exported.model->is_training());

  const auto original = tensors_of(model_);
  for (const LoadedModel* loaded : {&exported, &from_checkpoint}) {
    const auto tensors = tensors_of(loaded->model);
    ASSERT_EQ(tensors.size(), original.size());
    for (const auto& [name, tensor] : original) {
      ASSERT_EQ(tensors.count(name), 1u) << name;
      EXPECT_TRUE(at::equal(tensors.at(name), tensor)) << name;
    }
  }
  const Outputs reference = run_model(from_checkpoint.model);
  const Outputs actual = run_model(exported.model);
  EXPECT_TRUE(at::equal(actual.features.descriptor, reference.features.descriptor));
  EXPECT_TRUE(at::equal(actual.features.hidden, reference.features.hidden));
  EXPECT_TRUE(at::equal(actual.features.input, reference.features.input));
  EXPECT_TRUE(at::equal(actual.target, reference.target));
  EXPECT_TRUE(at::equal(actual.weight, reference.weight));
  EXPECT_TRUE(at::equal(actual.poses, reference.poses));
  EXPECT_TRUE(at::equal(actual.disps, reference.disps));
}

TEST_F(ModelFileTest, HalfStorageRoundsEachWeightToFloat16) {
  export_model(checkpoint_, dir_ / "full.fslam", false, "test");
  const ExportSummary half = export_model(checkpoint_, dir_ / "half.fslam", true, "test");
  EXPECT_EQ(half.storage_dtype, "float16");
  EXPECT_LT(half.bytes, static_cast<int64_t>(std::filesystem::file_size(dir_ / "full.fslam")) * 6 / 10);

  LoadedModel loaded = load_inference_model(dir_ / "half.fslam");
  EXPECT_EQ(loaded.metadata.storage_dtype, "float16");
  for (const auto& [name, tensor] : tensors_of(loaded.model)) {
    const at::Tensor original = tensors_of(model_).at(name);
    ASSERT_EQ(tensor.scalar_type(), original.scalar_type()) << name;  // back in float32 (integer buffers kept)
    if (!original.is_floating_point()) {
      EXPECT_TRUE(at::equal(tensor, original)) << name;
      continue;
    }
    // Exactly the fp16 rounding of each weight: relative error ≤ 2⁻¹¹ for normal values.
    EXPECT_TRUE(at::equal(tensor, original.to(at::kHalf).to(at::kFloat))) << name;
  }
  // Stated tolerance of the network's outputs with fp16-stored weights (docs/deployment.md).
  const Outputs reference = run_model(model_);
  const Outputs actual = run_model(loaded.model);
  EXPECT_LT(testing::relative_error(actual.features.descriptor, reference.features.descriptor), 1e-2);
  EXPECT_LT(testing::relative_error(actual.features.input, reference.features.input), 1e-2);
  EXPECT_LT(testing::relative_error(actual.target, reference.target), 1e-3);

  // Kept in float16 when asked (for GPU inference); integer buffers keep their type.
  LoadedModel kept = load_inference_model(dir_ / "half.fslam", c10::kCPU, c10::kHalf);
  for (const auto& [name, tensor] : tensors_of(kept.model)) {
    if (tensor.is_floating_point()) EXPECT_EQ(tensor.scalar_type(), at::kHalf) << name;
  }
}

TEST_F(ModelFileTest, ReExportingAnExportedFileKeepsItsSource) {
  export_model(checkpoint_, dir_ / "a.fslam", false, "test");
  export_model(dir_ / "a.fslam", dir_ / "b.fslam", true, "test");
  const LoadedModel b = load_inference_model(dir_ / "b.fslam");
  EXPECT_EQ(b.metadata.source_checkpoint, std::filesystem::absolute(checkpoint_).string());
  EXPECT_EQ(b.metadata.step, 42);
}

// Expects load_inference_model(path) to throw fslam::Error whose message contains each needle.
void expect_load_error(const std::filesystem::path& path, const std::vector<std::string>& needles) {
  try {
    load_inference_model(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const fslam::Error& error) {
    for (const std::string& needle : needles) {
      EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what() << "\nlacks: " << needle;
    }
  }
}

TEST_F(ModelFileTest, BrokenFilesGiveErrorsNamingTheFileAndTheProblem) {
  export_model(checkpoint_, dir_ / "model.fslam", false, "test");
  const std::string bytes = testing::read_file(dir_ / "model.fslam");

  expect_load_error(dir_ / "absent.fslam", {"absent.fslam", "does not exist"});
  expect_load_error(dir_, {"not a regular file"});

  write_bytes(dir_ / "truncated.fslam", bytes.substr(0, bytes.size() / 2));
  expect_load_error(dir_ / "truncated.fslam", {"truncated.fslam", "truncated"});

  std::mt19937 rng(5);
  std::string noise(4096, '\0');
  for (char& c : noise) c = static_cast<char>(rng() & 0xff);
  write_bytes(dir_ / "noise.fslam", noise);
  expect_load_error(dir_ / "noise.fslam", {"noise.fslam", "not a torch archive"});

  // Flipped bytes inside the weights (the bulk of the file): the zip structure survives, the payload does not.
  std::string flipped = bytes;
  for (size_t k = bytes.size() / 2; k < bytes.size() / 2 + 64; ++k) flipped[k] = static_cast<char>(~flipped[k]);
  write_bytes(dir_ / "flipped.fslam", flipped);
  expect_load_error(dir_ / "flipped.fslam", {"flipped.fslam", "corrupted"});
}

// Files exported before the one FNV-1a (base/fnv1a.h) carry a digest hashed from the standard offset basis with its
// last digit lost (1469598103934665603): they still load; a digest from neither basis is corruption.
TEST_F(ModelFileTest, DigestsOfEarlierVersionsAreAccepted) {
  export_model(checkpoint_, dir_ / "model.fslam", false, "test");
  torch::serialize::InputArchive in;
  in.load_from((dir_ / "model.fslam").string());
  c10::IValue weights;
  ASSERT_TRUE(in.try_read("weights", weights));
  // The digest as the earlier versions computed it: names, dtype, shape and bytes of each entry, in name order.
  std::map<std::string, at::Tensor> sorted;
  for (const auto& item : weights.toGenericDict()) sorted.emplace(item.key().toStringRef(), item.value().toTensor());
  uint64_t legacy = 1469598103934665603ULL;
  for (const auto& [name, tensor] : sorted) {
    legacy = base::fnv1a(name, legacy);
    const auto dtype = static_cast<int8_t>(tensor.scalar_type());
    legacy = base::fnv1a_bytes(&dtype, 1, legacy);
    for (const int64_t size : tensor.sizes()) legacy = base::fnv1a_bytes(&size, sizeof(size), legacy);
    const at::Tensor bytes = tensor.contiguous();
    legacy = base::fnv1a_bytes(bytes.data_ptr(), bytes.numel() * bytes.element_size(), legacy);
  }
  const auto rewrite = [&](const std::filesystem::path& path, uint64_t digest) {
    torch::serialize::OutputArchive out;
    for (const std::string& key : in.keys()) {
      c10::IValue value;
      ASSERT_TRUE(in.try_read(key, value)) << key;
      out.write(key, key == "weights_digest" ? c10::IValue(static_cast<int64_t>(digest)) : value);
    }
    out.save_to(path.string());
  };
  rewrite(dir_ / "legacy.fslam", legacy);
  EXPECT_NO_THROW(load_inference_model(dir_ / "legacy.fslam"));
  rewrite(dir_ / "wrong.fslam", legacy + 1);
  expect_load_error(dir_ / "wrong.fslam", {"wrong.fslam", "corrupted"});
}

TEST_F(ModelFileTest, WrongFormatOrVersionIsRejected) {
  {
    torch::serialize::OutputArchive archive;
    archive.write("format", c10::IValue(std::string("fslam.model")));
    archive.write("format_version", c10::IValue(int64_t{2}));
    archive.save_to((dir_ / "v2.fslam").string());
  }
  expect_load_error(dir_ / "v2.fslam", {"v2.fslam", "format version 2", "reads version 1"});
  {
    torch::serialize::OutputArchive archive;
    archive.write("format", c10::IValue(std::string("someone.else")));
    archive.save_to((dir_ / "other.fslam").string());
  }
  expect_load_error(dir_ / "other.fslam", {"other.fslam", "someone.else"});
  {
    torch::serialize::OutputArchive archive;
    archive.write("weights", c10::IValue(at::zeros({3})));
    archive.save_to((dir_ / "plain.pt").string());
  }
  expect_load_error(dir_ / "plain.pt", {"plain.pt", "neither an exported fslam model"});
  write_training_checkpoint(dir_ / "old.pt", model_, kCheckpointConfig, 1, 7);
  expect_load_error(dir_ / "old.pt", {"old.pt", "format version 7"});
}

TEST_F(ModelFileTest, WeightsThatDoNotFitTheConfigAreRejectedByName) {
  // The config says radius 3 (147-channel correlation features), the weights were trained with radius 2.
  std::string radius3 = kCheckpointConfig;
  radius3.replace(radius3.find("radius: 2"), 9, "radius: 3");
  write_training_checkpoint(dir_ / "radius.pt", model_, radius3, 1);
  expect_load_error(dir_ / "radius.pt", {"radius.pt", "update.", "has shape"});

  // The config says foundationstereo but the checkpoint holds a prior-free network.
  std::string with_prior = kCheckpointConfig;
  with_prior.replace(with_prior.find("prior: none"), 11, "prior: foundationstereo");
  write_training_checkpoint(dir_ / "prior.pt", model_, with_prior, 1);
  expect_load_error(dir_ / "prior.pt", {"prior.pt", "trained with prior 'none'"});

  // A config key the model section does not know.
  write_training_checkpoint(dir_ / "key.pt", model_, "model:\n  prior: none\n  corr_radios: 2\n", 1);
  expect_load_error(dir_ / "key.pt", {"key.pt", "model.corr_radios"});
}

TEST(ModelFile, FoundationStereoPriorWeightsAreInsideTheExportedFile) {
  const auto dir = testing::make_temp_dir("model_file_prior");
  at::manual_seed(11);
  net::HybridFlowNetOptions options;
  options.prior = net::PriorKind::kFoundationStereo;
  net::HybridFlowNet model(options);
  write_training_checkpoint(dir / "ckpt.pt", model, model_config_yaml(options), 5);
  const ExportSummary summary = export_model(dir / "ckpt.pt", dir / "model.fslam", true, "test");
  EXPECT_EQ(summary.prior, net::PriorKind::kFoundationStereo);
  const LoadedModel loaded = load_inference_model(dir / "model.fslam");
  ASSERT_NE(loaded.model->prior_branch(), nullptr);
  int64_t prior_tensors = 0;
  const auto original = model->prior_branch()->named_parameters();
  for (const auto& item : loaded.model->prior_branch()->named_parameters()) {
    EXPECT_TRUE(at::equal(item.value(), original[item.key()].to(at::kHalf).to(at::kFloat))) << item.key();
    ++prior_tensors;
  }
  EXPECT_GT(prior_tensors, 100);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fslam::io
