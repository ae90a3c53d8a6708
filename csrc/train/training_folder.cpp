#include "fslam/train/training_folder.h"

#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "fslam/util/check.h"

namespace fslam::train {
namespace fs = std::filesystem;

const char* const kTrainingLogHeader =
    "step,loss,pose_loss,residual_loss,flow_loss,rotation_error_deg,translation_error,flow_epe,lr,runs,skipped,"
    "steps_per_second,target_loss";
const char* const kValidationLogHeader = "step,clips,rotation_error_deg,translation_error,flow_epe,seconds";

namespace {

std::ofstream open_for_append(const fs::path& path, const char* header) {
  const bool fresh = !fs::exists(path);
  std::ofstream out(path, std::ios::app);
  FSLAM_CHECK(out.good(), "cannot append to '", path.string(), "'");
  if (fresh) out << header << '\n';
  out << std::setprecision(9);
  return out;
}

}  // namespace

fs::path TrainingFolder::checkpoint(int64_t step) const {
  char name[64];
  std::snprintf(name, sizeof(name), "step_%08lld.pt", static_cast<long long>(step));
  return checkpoints() / name;
}

fs::path TrainingFolder::latest_checkpoint() const {
  if (!fs::is_directory(checkpoints())) return {};
  fs::path best;
  for (const auto& entry : fs::directory_iterator(checkpoints())) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("step_", 0) == 0 && entry.path().extension() == ".pt" && (best.empty() || name > best.filename()))
      best = entry.path();
  }
  return best;
}

void append_training_log(const fs::path& path, const StepReport& r, double steps_per_second) {
  std::ofstream out = open_for_append(path, kTrainingLogHeader);
  out << r.step << ',' << r.loss << ',' << r.pose_loss << ',' << r.residual_loss << ',' << r.flow_loss << ','
      << r.rotation_error_deg << ',' << r.translation_error << ',' << r.flow_epe << ',' << r.lr << ',' << r.runs << ','
      << (r.skipped ? 1 : 0) << ',' << steps_per_second << ',' << r.target_loss << '\n';
}

void append_validation_log(const fs::path& path, int64_t step, const ValidationReport& r) {
  std::ofstream out = open_for_append(path, kValidationLogHeader);
  out << step << ',' << r.clips << ',' << r.rotation_error_deg << ',' << r.translation_error << ',' << r.flow_epe << ','
      << r.seconds << '\n';
}

std::map<std::string, std::vector<double>> read_log_columns(const fs::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in.good(), "cannot read '", path.string(), "'");
  std::string line;
  FSLAM_CHECK(static_cast<bool>(std::getline(in, line)), "'", path.string(), "' is empty");
  std::vector<std::string> names;
  for (std::stringstream header(line); std::getline(header, line, ',');) names.push_back(line);
  std::map<std::string, std::vector<double>> columns;
  for (int64_t row = 2; std::getline(in, line); ++row) {
    std::stringstream fields(line);
    std::string field;
    for (size_t k = 0; k < names.size(); ++k) {
      FSLAM_CHECK(static_cast<bool>(std::getline(fields, field, ',')), "'", path.string(), "' line ", row,
                  " has fewer than ", names.size(), " fields");
      try {
        columns[names[k]].push_back(std::stod(field));
      } catch (const std::exception&) {
        throw Error("'" + path.string() + "' line " + std::to_string(row) + ": '" + field + "' is not a number");
      }
    }
  }
  return columns;
}

}  // namespace fslam::train
