#include "fslam/eval/dataset_evaluation.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "fslam/eval/trajectory_io.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

struct SequenceSpec {
  std::string name, directory;
};

std::vector<SequenceSpec> sequences_of(const DatasetEvalOptions& o) {
  std::vector<SequenceSpec> out;
  if (o.dataset == "tum") {
    for (const char* s : {"360", "desk", "desk2", "floor", "plant", "room", "rpy", "teddy", "xyz"})
      out.push_back({s, std::string("rgbd_dataset_freiburg1_") + s});
  } else if (o.dataset == "euroc") {
    for (const char* s : {"MH_01_easy", "MH_02_easy", "MH_03_medium", "MH_04_difficult", "MH_05_difficult",
                          "V1_01_easy", "V1_02_medium", "V1_03_difficult", "V2_01_easy", "V2_02_medium",
                          "V2_03_difficult"}) {
      std::string name = s;
      name = name.substr(0, name.find('_', 3));  // MH_01, V1_02 ...
      name.erase(std::remove(name.begin(), name.end(), '_'), name.end());  // MH01, V102
      out.push_back({name, s});
    }
  } else {
    FSLAM_CHECK(std::filesystem::is_directory(o.root), "evaluate: dataset root ", o.root.string(),
                " is not a directory");
    for (const auto& entry : std::filesystem::directory_iterator(o.root)) {
      if (entry.is_directory() && (std::filesystem::exists(entry.path() / "groundtruth.txt") ||
                                   std::filesystem::exists(entry.path() / "pose_left.txt")))
        out.push_back({entry.path().filename().string(), entry.path().filename().string()});
    }
    std::sort(out.begin(), out.end(), [](const SequenceSpec& a, const SequenceSpec& b) { return a.name < b.name; });
    FSLAM_CHECK(!out.empty(), "evaluate: no sub-directory of ", o.root.string(),
                " holds a groundtruth.txt (or a TartanAir pose_left.txt)");
  }
  return out;
}

std::filesystem::path first_existing(const std::vector<std::filesystem::path>& candidates) {
  for (const auto& p : candidates)
    if (std::filesystem::is_regular_file(p)) return p;
  return {};
}

Trajectory to_cam0(const Trajectory& body, const Eigen::Matrix4d& t_bs) {
  Trajectory cam = body;
  const Eigen::Matrix3d r_bs = t_bs.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = t_bs.topRightCorner<3, 1>();
  const Eigen::Quaterniond q_bs(r_bs);
  for (std::size_t i = 0; i < cam.size(); ++i) {
    cam.positions[i] = body.positions[i] + body.orientations[i] * t;
    cam.orientations[i] = (body.orientations[i] * q_bs).normalized();
  }
  return cam;
}

std::string fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

}  // namespace

void DatasetEvalOptions::check() const {
  FSLAM_CHECK(dataset == "tum" || dataset == "euroc" || dataset == "eth3d" || dataset == "7scenes" ||
                  dataset == "tartanair",
              "evaluate: unknown dataset '", dataset, "' (expected tum, euroc, eth3d, 7scenes or tartanair)");
  FSLAM_CHECK(std::filesystem::is_directory(root), "evaluate: dataset root ", root.string(), " is not a directory");
  FSLAM_CHECK(std::filesystem::is_directory(results), "evaluate: results ", results.string(), " is not a directory");
  FSLAM_CHECK(auc_tau > 0, "evaluate: auc_tau must be > 0");
  trajectory.check();
}

Eigen::Matrix4d read_euroc_sensor_extrinsics(const std::filesystem::path& sensor_yaml) {
  std::ifstream in(sensor_yaml);
  FSLAM_CHECK(in.good(), "cannot open ", sensor_yaml.string());
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  const std::size_t key = text.find("T_BS:");
  FSLAM_CHECK(key != std::string::npos, sensor_yaml.string(), ": no T_BS entry");
  const std::size_t open = text.find('[', text.find("data:", key));
  const std::size_t close = text.find(']', open);
  FSLAM_CHECK(open != std::string::npos && close != std::string::npos, sensor_yaml.string(),
              ": T_BS has no data: [...] list");
  std::string list = text.substr(open + 1, close - open - 1);
  std::replace(list.begin(), list.end(), ',', ' ');
  std::istringstream values(list);
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) {
    FSLAM_CHECK(static_cast<bool>(values >> m(i / 4, i % 4)), sensor_yaml.string(),
                ": T_BS data must hold 16 numbers");
  }
  FSLAM_CHECK(std::abs(m.topLeftCorner<3, 3>().determinant() - 1.0) < 1e-3, sensor_yaml.string(),
              ": T_BS rotation is not a rotation");
  return m;
}

DatasetEvaluation evaluate_dataset(const DatasetEvalOptions& o) {
  o.check();
  DatasetEvaluation ev;
  ev.dataset = o.dataset;
  ev.alignment = to_string(o.trajectory.alignment);
  double sum = 0;
  std::vector<std::optional<double>> errors;
  for (const SequenceSpec& spec : sequences_of(o)) {
    SequenceResult r;
    r.name = spec.name;
    r.directory = spec.directory;
    try {
      const std::filesystem::path seq = o.root / spec.directory;
      const std::filesystem::path gt_path =
          o.dataset == "euroc" ? first_existing({seq / "mav0" / "state_groundtruth_estimate0" / "data.csv"})
                               : first_existing({seq / "groundtruth.txt", seq / "pose_left.txt"});
      FSLAM_CHECK(!gt_path.empty(), "no ground truth under ", seq.string());
      const std::filesystem::path est_path =
          first_existing({o.results / (spec.directory + ".txt"), o.results / (spec.name + ".txt"),
                          o.results / spec.directory / "trajectory.txt", o.results / spec.name / "trajectory.txt"});
      FSLAM_CHECK(!est_path.empty(), "no estimate for ", spec.name, " under ", o.results.string());
      Trajectory gt = read_trajectory(gt_path);
      if (o.dataset == "euroc" && o.euroc_cam0) {
        const std::filesystem::path sensor = seq / "mav0" / "cam0" / "sensor.yaml";
        if (std::filesystem::exists(sensor)) gt = to_cam0(gt, read_euroc_sensor_extrinsics(sensor));
      }
      const AteResult ate = compute_ate(gt, read_trajectory(est_path), o.trajectory);
      r.ok = true;
      r.pairs = ate.pairs.size();
      r.scale = ate.transform.scale;
      r.stats = ate.stats;
      sum += r.stats.rmse;
      ++ev.succeeded;
      errors.emplace_back(r.stats.rmse);
    } catch (const std::exception& e) {
      r.ok = false;
      r.error = e.what();
      errors.emplace_back(std::nullopt);
    }
    ev.sequences.push_back(r);
  }
  ev.mean_rmse = ev.succeeded ? sum / static_cast<double>(ev.succeeded) : 0.0;
  if (o.dataset == "eth3d") ev.auc = ate_auc(errors, o.auc_tau, o.auc_definition);
  return ev;
}

std::string to_markdown(const DatasetEvaluation& ev) {
  std::ostringstream out;
  out << "ATE RMSE [m], " << ev.dataset << ", alignment " << ev.alignment << "\n\n";
  out << "| sequence | pairs | ATE RMSE [m] | scale |\n|---|---:|---:|---:|\n";
  for (const SequenceResult& r : ev.sequences) {
    if (r.ok)
      out << "| " << r.name << " | " << r.pairs << " | " << fixed(r.stats.rmse, 3) << " | " << fixed(r.scale, 3)
          << " |\n";
    else
      out << "| " << r.name << " | - | - | - |\n";
  }
  out << "| avg (" << ev.succeeded << "/" << ev.sequences.size() << ") | | "
      << (ev.succeeded ? fixed(ev.mean_rmse, 3) : std::string("-")) << " | |\n";
  if (ev.auc) out << "\nAUC " << fixed(*ev.auc, 3) << " (definition unverified against the paper)\n";
  bool failures = false;
  for (const SequenceResult& r : ev.sequences) {
    if (r.ok) continue;
    if (!failures) out << "\nFailed or missing:\n";
    failures = true;
    out << "- " << r.name << ": " << r.error << "\n";
  }
  return out.str();
}

std::string to_csv(const DatasetEvaluation& ev) {
  std::ostringstream out;
  out << "sequence,pairs,ate_rmse_m,ate_mean_m,ate_median_m,ate_max_m,scale,status\n";
  out << std::setprecision(12);
  for (const SequenceResult& r : ev.sequences) {
    if (r.ok)
      out << r.name << "," << r.pairs << "," << r.stats.rmse << "," << r.stats.mean << "," << r.stats.median << ","
          << r.stats.max << "," << r.scale << ",ok\n";
    else
      out << r.name << ",,,,,,,failed\n";
  }
  out << "avg,,";
  if (ev.succeeded) out << ev.mean_rmse;
  out << ",,,,," << ev.succeeded << "/" << ev.sequences.size() << "\n";
  if (ev.auc) out << "auc,,," << *ev.auc << ",,,,\n";
  return out.str();
}

}  // namespace fslam::eval
