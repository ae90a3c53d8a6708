// The deployment file `model.fslam` written by `fslam export`, and the loader that builds a ready-to-run
// HybridFlowNet from it or from a training checkpoint (docs/deployment.md).
//
// `model.fslam` is one torch::serialize archive (a zip) holding
//   format          "fslam.model" (kModelFileFormat)          format_version  1 (kModelFileVersion)
//   config          the `model:` section (YAML, io/model_config.h) that builds the network
//   weights         a dict {parameter or buffer name → tensor} of the whole network, the frozen prior included
//   weights_digest  64-bit FNV-1a over names, dtypes, shapes and bytes of `weights` (detects corrupted payloads,
//                   which the zip reader does not check)
//   step, source_checkpoint, project_version, created_utc, storage_dtype ("float32" | "float16")
// No optimiser state. With half storage the floating-point weights are stored as float16 (integer buffers as they
// are) and converted back on load.
//
// A training checkpoint (io/training_checkpoint.h, the layout Trainer::save_checkpoint writes) is recognised by its
// integer `format_version` and read through its `config` (the run's resolved YAML), `prior`, `step` and `model`;
// its optimiser state is ignored.
#pragma once

#include <c10/core/Device.h>
#include <c10/core/ScalarType.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include "fslam/net/hybrid_flow_net.h"

namespace fslam::io {

inline constexpr const char* kModelFileFormat = "fslam.model";
inline constexpr int64_t kModelFileVersion = 1;

enum class ModelFileKind { kExported, kTrainingCheckpoint };

struct ModelMetadata {
  ModelFileKind kind = ModelFileKind::kExported;
  int64_t format_version = 0;             // of the file that was read
  int64_t step = 0;                       // training steps behind the weights
  std::string source_checkpoint;          // the training checkpoint the weights came from
  std::string project_version;            // fslam version that exported it ("" for a training checkpoint)
  std::string created_utc;                // ISO 8601, e.g. 2026-12-12T19:30:00Z ("" for a training checkpoint)
  std::string storage_dtype = "float32";  // how the weights are stored in the file
};

struct LoadedModel {
  net::HybridFlowNet model{nullptr};  // in eval mode, on the requested device and dtype
  net::HybridFlowNetOptions options;  // as built from the stored config
  std::string config_yaml;            // the `model:` section (model_config_yaml(options))
  ModelMetadata metadata;
  int64_t parameter_count = 0;  // elements of all parameters (buffers excluded)
};

// Detects the file's kind, builds the network from its stored config, loads and checks every weight, moves it to
// `device` with floating-point weights in `dtype` (kFloat, or kHalf to keep fp16 weights for GPU inference) and
// puts it in eval mode. Throws fslam::Error naming `path` and the problem for a missing, truncated, corrupted,
// unrecognised or wrong-version file, and naming the key for weights that do not fit the config (missing, extra,
// wrong shape).
LoadedModel load_inference_model(const std::filesystem::path& path, const c10::Device& device = c10::kCPU,
                                 c10::ScalarType dtype = c10::kFloat);

// Copies the weights of `path` (an exported model or a training checkpoint) into `model`, built by the caller from its
// own config: fine-tuning from a trained network (`train.initial_weights`). Options that hold no weights (the BA's,
// the loss weights) may differ from the file's; every parameter and buffer of `model` must be in the file with its
// shape and the file must hold nothing else, or fslam::Error names `path` and the key.
void load_weights_into(net::HybridFlowNet& model, const std::filesystem::path& path);

struct ModelWriteOptions {
  bool half = false;  // store floating-point weights as float16
  int64_t step = 0;
  std::string source_checkpoint;
  std::string project_version;
};

// Writes `model` (any device/dtype) as a `model.fslam` file, atomically. Returns the bytes written.
int64_t write_model_file(const std::filesystem::path& path, const net::HybridFlowNet& model,
                         const ModelWriteOptions& options);

struct ExportSummary {
  int64_t bytes = 0;
  int64_t parameter_count = 0;
  std::string storage_dtype;
  int64_t step = 0;
  net::PriorKind prior = net::PriorKind::kNone;
};

// `fslam export`: loads `input` (a training checkpoint or an exported file) and writes it to `output`. The source
// recorded is `input`'s own source_checkpoint when it is already an exported file.
ExportSummary export_model(const std::filesystem::path& input, const std::filesystem::path& output, bool half,
                           const std::string& project_version);

}  // namespace fslam::io
