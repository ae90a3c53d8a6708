#include "fslam/io/training_checkpoint.h"

#include <torch/serialize/output-archive.h>

#include "fslam/io/archive_file.h"
#include "fslam/util/check.h"

namespace fslam::io {
namespace {

std::string named(const std::filesystem::path& path) {
  return "checkpoint '" + path.string() + "'";
}

c10::IValue entry(torch::serialize::InputArchive& archive, const char* key, const std::filesystem::path& path) {
  c10::IValue value;
  try {
    if (archive.try_read(key, value)) return value;
  } catch (const c10::Error& error) {
    throw Error(named(path) + ": cannot read its '" + key + "' entry (corrupted?): " + error.what_without_backtrace());
  }
  return {};
}

int64_t required_int(torch::serialize::InputArchive& archive, const char* key, const std::filesystem::path& path) {
  const c10::IValue value = entry(archive, key, path);
  FSLAM_CHECK(value.isInt(), named(path), " has no integer '", key, "'");
  return value.toInt();
}

std::string required_string(torch::serialize::InputArchive& archive, const char* key,
                            const std::filesystem::path& path) {
  const c10::IValue value = entry(archive, key, path);
  FSLAM_CHECK(value.isString(), named(path), " has no text '", key, "'");
  return value.toStringRef();
}

torch::serialize::InputArchive required_archive(torch::serialize::InputArchive& archive, const char* key,
                                                const std::filesystem::path& path) {
  torch::serialize::InputArchive nested;
  bool found = false;
  try {
    found = archive.try_read(key, nested);
  } catch (const c10::Error& error) {
    throw Error(named(path) + ": cannot read its '" + key + "' state (corrupted?): " + error.what_without_backtrace());
  }
  FSLAM_CHECK(found, named(path), " lacks the '", key, "' state");
  return nested;
}

}  // namespace

void write_training_checkpoint(const std::filesystem::path& path, const TrainingCheckpointHeader& header,
                               torch::serialize::OutputArchive& model, torch::serialize::OutputArchive& optimizer) {
  torch::serialize::OutputArchive archive;
  archive.write("format_version", c10::IValue(kTrainingCheckpointVersion));
  archive.write("step", c10::IValue(header.step));
  archive.write("skipped_steps", c10::IValue(header.skipped_steps));
  archive.write("loader_position", c10::IValue(header.loader_position));
  archive.write("config", c10::IValue(header.config_yaml));
  archive.write("prior", c10::IValue(header.prior));
  if (header.optimizer_kind) archive.write("optimizer_kind", c10::IValue(*header.optimizer_kind));
  if (header.amp_scale && header.amp_growth_tracker) {
    archive.write("amp_scale", c10::IValue(*header.amp_scale));
    archive.write("amp_growth_tracker", c10::IValue(*header.amp_growth_tracker));
  }
  archive.write("model", model);
  archive.write("optimizer", optimizer);
  write_archive_atomic(archive, path);
}

TrainingCheckpointHeader read_training_checkpoint_header(torch::serialize::InputArchive& archive,
                                                         const std::filesystem::path& path) {
  const c10::IValue version = entry(archive, "format_version", path);
  FSLAM_CHECK(version.isInt(), named(path), " has no format version: not an fslam training checkpoint");
  FSLAM_CHECK(version.toInt() == kTrainingCheckpointVersion, named(path), " has format version ", version.toInt(),
              ", this fslam reads version ", kTrainingCheckpointVersion);
  TrainingCheckpointHeader header;
  header.step = required_int(archive, "step", path);
  header.skipped_steps = required_int(archive, "skipped_steps", path);
  header.loader_position = required_int(archive, "loader_position", path);
  header.config_yaml = required_string(archive, "config", path);
  header.prior = required_string(archive, "prior", path);
  const c10::IValue kind = entry(archive, "optimizer_kind", path);
  if (kind.isString()) header.optimizer_kind = kind.toStringRef();
  const c10::IValue scale = entry(archive, "amp_scale", path), tracker = entry(archive, "amp_growth_tracker", path);
  if (scale.isDouble() && tracker.isInt()) {
    header.amp_scale = scale.toDouble();
    header.amp_growth_tracker = tracker.toInt();
  }
  return header;
}

torch::serialize::InputArchive read_training_checkpoint_model(torch::serialize::InputArchive& archive,
                                                              const std::filesystem::path& path) {
  return required_archive(archive, "model", path);
}

TrainingCheckpoint read_training_checkpoint(const std::filesystem::path& path, c10::Device device) {
  FSLAM_CHECK(std::filesystem::exists(path), named(path), " does not exist");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string(), device);
  } catch (const c10::Error& error) {
    throw Error("cannot read " + named(path) +
                " (truncated or not an fslam checkpoint): " + error.what_without_backtrace());
  }
  TrainingCheckpoint checkpoint;
  checkpoint.header = read_training_checkpoint_header(archive, path);
  checkpoint.model = required_archive(archive, "model", path);
  checkpoint.optimizer = required_archive(archive, "optimizer", path);
  return checkpoint;
}

}  // namespace fslam::io
