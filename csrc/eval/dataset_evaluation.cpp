#include "fslam/eval/dataset_evaluation.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>

#include "fslam/base/dataset_registry.h"
#include "fslam/base/euroc_sensor.h"
#include "fslam/base/ply.h"
#include "fslam/base/run_folder.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

namespace fs = std::filesystem;

using SequenceSpec = base::BenchmarkSequence;

// Directories below `dir` (down to `depth` levels) that hold `file`, as paths relative to `root`.
void find_sequence_dirs(const fs::path& root, const fs::path& dir, const std::string& file, int depth,
                        std::vector<SequenceSpec>& out) {
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_directory()) continue;
    if (fs::is_regular_file(entry.path() / file)) {
      const std::string relative = fs::relative(entry.path(), root).generic_string();
      out.push_back({relative, relative});
    } else if (depth > 1) {
      find_sequence_dirs(root, entry.path(), file, depth - 1, out);
    }
  }
}

std::vector<SequenceSpec> sequences_of(const DatasetEvalOptions& o) {
  const base::DatasetInfo& dataset = base::dataset_info(o.dataset);
  std::vector<SequenceSpec> out = dataset.sequences;
  if (!o.sequences.empty()) {
    // An entry of the fixed list (by directory or short name) keeps its short name.
    std::vector<SequenceSpec> chosen;
    for (const std::string& s : o.sequences) {
      const auto known = std::find_if(out.begin(), out.end(),
                                      [&](const SequenceSpec& spec) { return spec.directory == s || spec.name == s; });
      chosen.push_back(known != out.end() ? *known : SequenceSpec{s, s});
    }
    return chosen;
  }
  if (!out.empty()) return out;
  const std::string& file = dataset.sequence_marker;
  find_sequence_dirs(o.root, o.root, file, dataset.marker_depth, out);
  std::sort(out.begin(), out.end(), [](const SequenceSpec& a, const SequenceSpec& b) { return a.name < b.name; });
  FSLAM_CHECK(!out.empty(), "evaluate: no directory below ", o.root.string(), " holds a ", file);
  return out;
}

fs::path first_existing(const std::vector<fs::path>& candidates) {
  for (const auto& p : candidates)
    if (fs::is_regular_file(p)) return p;
  return {};
}

base::Trajectory read_ground_truth(const DatasetEvalOptions& o, const fs::path& seq, bool est_has_stamps) {
  base::GroundTruthOptions options;
  options.frame_rate = o.frame_rate;
  options.index_stamps = est_has_stamps;
  options.euroc_cam0 = o.euroc_cam0;
  return base::read_ground_truth(base::dataset_info(o.dataset), seq, options);
}

std::vector<Eigen::Vector3d> read_reference_cloud(const DatasetEvalOptions& o, const fs::path& seq) {
  const base::DatasetInfo& dataset = base::dataset_info(o.dataset);
  if (o.reference_cloud.empty() && dataset.id == base::Dataset::kSevenScenes) return fuse_7scenes_depth(seq, o.fusion);
  const fs::path path = seq / (o.reference_cloud.empty() ? dataset.reference_cloud : o.reference_cloud);
  FSLAM_CHECK(fs::is_regular_file(path), "no reference cloud ", path.string(),
              dataset.id == base::Dataset::kEuroc && o.reference_cloud.empty()
                  ? " (EuRoC's laser scans exist for the Vicon rooms V1 and V2 only)"
                  : "");
  std::vector<Eigen::Vector3d> cloud = base::read_ply(path).points;
  const fs::path sensor = path.parent_path() / "sensor.yaml";
  if (dataset.id == base::Dataset::kEuroc && o.reference_cloud.empty() && fs::exists(sensor)) {
    // The scan is in its sensor's frame: T_BS of mav0/pointcloud0/sensor.yaml moves it into the body frame.
    if (const std::optional<base::Rigid3d> body_from_sensor = base::read_euroc_body_from_sensor(sensor))
      for (auto& p : cloud) p = *body_from_sensor * p;
  }
  return cloud;
}

// Candidate result folders of a sequence: RESULTS/D, RESULTS/S, RESULTS/F (F = D with '/' → '_').
std::vector<fs::path> result_dirs(const fs::path& results, const SequenceSpec& spec) {
  std::string flat = spec.directory;
  std::replace(flat.begin(), flat.end(), '/', '_');
  std::vector<fs::path> dirs;
  for (const std::string& n : {spec.directory, spec.name, flat}) {
    const fs::path d = results / n;
    if (std::find(dirs.begin(), dirs.end(), d) == dirs.end()) dirs.push_back(d);
  }
  return dirs;
}

// The run folder's file with the poses evaluated (base/run_folder.h).
const char* estimate_file(const DatasetEvalOptions& o) {
  return o.keyframes ? base::RunFolder::kKeyframePoses : base::RunFolder::kTrajectory;
}

fs::path estimate_path(const DatasetEvalOptions& o, const std::vector<fs::path>& dirs) {
  std::vector<fs::path> candidates;
  for (const fs::path& d : dirs) candidates.push_back(d / estimate_file(o));
  if (!o.keyframes) {
    for (const fs::path& d : dirs) candidates.push_back(fs::path(d.string() + ".txt"));
  }
  return first_existing(candidates);
}

fs::path result_file(const std::vector<fs::path>& dirs, const char* name) {
  std::vector<fs::path> candidates;
  for (const fs::path& d : dirs) candidates.push_back(d / name);
  return first_existing(candidates);
}

std::string fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

// Distances in metres: millimetres and above with 3 decimals; below that 3 significant digits, so that a
// sub-millimetre ATE (an oracle run's 4.97e-5 m) reads 0.0000497 instead of 0.000. Below a nanometre a value is the
// alignment's floating-point noise (double precision on metre-scale scenes) and prints as 0.000.
std::string metres(double v) {
  const double magnitude = std::abs(v);
  if (magnitude >= 0.0005 || magnitude < 1e-9) return fixed(magnitude < 1e-9 ? 0.0 : v, 3);
  const int leading_digit_exponent = static_cast<int>(std::floor(std::log10(magnitude)));
  return fixed(v, 2 - leading_digit_exponent);
}

}  // namespace

void DatasetEvalOptions::check() const {
  try {
    base::dataset_info(dataset);
  } catch (const Error& e) {
    throw Error(std::string("evaluate: ") + e.what());
  }
  FSLAM_CHECK(fs::is_directory(root), "evaluate: dataset root ", root.string(), " is not a directory");
  FSLAM_CHECK(fs::is_directory(results), "evaluate: results ", results.string(), " is not a directory");
  FSLAM_CHECK(auc_tau > 0, "evaluate: auc_tau must be > 0");
  FSLAM_CHECK(frame_rate > 0 && std::isfinite(frame_rate), "evaluate: frame_rate must be > 0, got ", frame_rate);
  for (const std::string& s : sequences) FSLAM_CHECK(!s.empty(), "evaluate: empty sequence name");
  trajectory.check();
  map_metrics.check();
  fusion.check();
}

DatasetEvaluation evaluate_dataset(const DatasetEvalOptions& o) {
  o.check();
  DatasetEvaluation ev;
  ev.dataset = o.dataset;
  ev.alignment = to_string(o.trajectory.alignment);
  ev.keyframes = o.keyframes;
  ev.max_distance = o.map_metrics.max_distance;
  ev.icp_iterations = o.map_metrics.icp_iterations;
  ev.auc_tau = o.auc_tau;
  ev.auc_definition = o.auc_definition;
  const std::vector<SequenceSpec> specs = sequences_of(o);
  ev.has_map = o.map;
  for (const SequenceSpec& spec : specs) {
    if (!result_file(result_dirs(o.results, spec), base::RunFolder::kCloud).empty()) ev.has_map = true;
  }
  double sum = 0, sum_acc = 0, sum_comp = 0, sum_cf = 0, sum_fps = 0;
  std::vector<std::optional<double>> errors;
  for (const SequenceSpec& spec : specs) {
    SequenceResult r;
    r.name = spec.name;
    r.directory = spec.directory;
    const fs::path seq = o.root / spec.directory;
    const std::vector<fs::path> dirs = result_dirs(o.results, spec);
    AteResult ate;
    try {
      const fs::path est_path = estimate_path(o, dirs);
      FSLAM_CHECK(!est_path.empty(), "no ", estimate_file(o), " for ", spec.name, " under ", o.results.string());
      const base::Trajectory est = base::read_trajectory(est_path);
      ate = compute_ate(read_ground_truth(o, seq, est.has_stamps()), est, o.trajectory);
      r.ok = true;
      r.pairs = ate.pairs.size();
      r.scale = ate.transform.scale;
      r.stats = ate.stats;
      sum += r.stats.rmse;
      ++ev.succeeded;
      errors.emplace_back(r.stats.rmse);
    } catch (const std::exception& e) {
      r.error = e.what();
      errors.emplace_back(std::nullopt);
    }
    if (ev.has_map) {
      try {
        FSLAM_CHECK(r.ok, "no trajectory alignment (the ATE failed)");
        const fs::path cloud = result_file(dirs, base::RunFolder::kCloud);
        FSLAM_CHECK(!cloud.empty(), "no ", base::RunFolder::kCloud, " for ", spec.name, " under ", o.results.string());
        r.map = compute_map_metrics(base::read_ply(cloud).points, read_reference_cloud(o, seq), ate.transform,
                                    o.map_metrics);
        sum_acc += r.map->accuracy;
        sum_comp += r.map->completion;
        sum_cf += r.map->chamfer;
        ++ev.map_succeeded;
      } catch (const std::exception& e) {
        r.map_error = e.what();
      }
    }
    const fs::path stats = result_file(dirs, base::RunFolder::kStats);
    if (!stats.empty()) {
      try {
        r.run = base::read_run_stats(stats);
        if (r.run->fps) {
          ev.has_fps = true;
          sum_fps += *r.run->fps;
          ++ev.fps_count;
        }
      } catch (const std::exception& e) {
        r.run_error = e.what();
      }
    }
    ev.sequences.push_back(r);
  }
  const auto mean = [](double s, std::size_t n) { return n ? s / static_cast<double>(n) : 0.0; };
  ev.mean_rmse = mean(sum, ev.succeeded);
  ev.mean_accuracy = mean(sum_acc, ev.map_succeeded);
  ev.mean_completion = mean(sum_comp, ev.map_succeeded);
  ev.mean_chamfer = mean(sum_cf, ev.map_succeeded);
  ev.mean_fps = mean(sum_fps, ev.fps_count);
  if (base::dataset_info(o.dataset).id == base::Dataset::kEth3d) ev.auc = ate_auc(errors, o.auc_tau, o.auc_definition);
  return ev;
}

std::string to_markdown(const DatasetEvaluation& ev) {
  std::ostringstream out;
  out << "ATE RMSE [m], " << ev.dataset << ", alignment " << ev.alignment << (ev.keyframes ? ", keyframes only" : "")
      << "\n";
  if (ev.has_map) {
    out << "Map [m]: accuracy, completion, Chamfer; distances clipped at " << ev.max_distance << " m; "
        << (ev.icp_iterations > 0 ? "ICP " + std::to_string(ev.icp_iterations) + " iterations" : "no ICP")
        << " after the trajectory's alignment\n";
  }
  out << "\n| sequence | pairs | ATE RMSE [m] | scale |" << (ev.has_map ? " Acc. | Comp. | Cf. |" : "")
      << (ev.has_fps ? " FPS |" : "") << "\n|---|---:|---:|---:|" << (ev.has_map ? "---:|---:|---:|" : "")
      << (ev.has_fps ? "---:|" : "") << "\n";
  for (const SequenceResult& r : ev.sequences) {
    out << "| " << r.name << " | ";
    if (r.ok)
      out << r.pairs << " | " << metres(r.stats.rmse) << " | " << fixed(r.scale, 3) << " |";
    else
      out << "- | - | - |";
    if (ev.has_map) {
      if (r.map)
        out << " " << metres(r.map->accuracy) << " | " << metres(r.map->completion) << " | " << metres(r.map->chamfer)
            << " |";
      else
        out << " - | - | - |";
    }
    if (ev.has_fps) out << " " << (r.run && r.run->fps ? fixed(*r.run->fps, 1) : std::string("-")) << " |";
    out << "\n";
  }
  out << "| avg (" << ev.succeeded << "/" << ev.sequences.size() << ") | | "
      << (ev.succeeded ? metres(ev.mean_rmse) : std::string("-")) << " | |";
  if (ev.has_map) {
    if (ev.map_succeeded)
      out << " " << metres(ev.mean_accuracy) << " | " << metres(ev.mean_completion) << " | " << metres(ev.mean_chamfer)
          << " |";
    else
      out << " - | - | - |";
  }
  if (ev.has_fps) out << " " << (ev.fps_count ? fixed(ev.mean_fps, 1) : std::string("-")) << " |";
  out << "\n";
  if (ev.has_map && ev.map_succeeded < ev.sequences.size())
    out << "\nMap averages over " << ev.map_succeeded << "/" << ev.sequences.size() << " sequences.\n";
  if (ev.auc) {
    if (ev.auc_definition == AucDefinition::kEth3d)
      out << "\nAUC " << fixed(*ev.auc, 3) << " (ETH3D: area under the cumulative ATE curve up to "
          << fixed(100 * ev.auc_tau, 1) << " cm, cm x sequences)\n";
    else
      out << "\nAUC " << fixed(*ev.auc, 3) << " (normalized: mean of max(0, 1 - e/tau), tau "
          << fixed(100 * ev.auc_tau, 1) << " cm)\n";
  }
  bool listed = false;
  const auto list = [&](const std::string& name, const std::string& what, const std::string& why) {
    if (!listed) out << "\nFailed or missing:\n";
    listed = true;
    out << "- " << name << what << ": " << why << "\n";
  };
  for (const SequenceResult& r : ev.sequences) {
    if (!r.ok) list(r.name, "", r.error);
    if (ev.has_map && !r.map && r.ok) list(r.name, " (map)", r.map_error);
    if (!r.run_error.empty()) list(r.name, " (stats.json)", r.run_error);
  }
  return out.str();
}

std::string to_csv(const DatasetEvaluation& ev) {
  std::ostringstream out;
  out << "sequence,pairs,ate_rmse_m,ate_mean_m,ate_median_m,ate_max_m,scale,status";
  if (ev.has_map) out << ",accuracy_m,completion_m,chamfer_m,accuracy_rmse_m,completion_rmse_m,chamfer_rmse_m";
  if (ev.has_fps) out << ",frames,keyframes,fps";
  out << "\n" << std::setprecision(12);
  const auto cell = [&](const std::optional<double>& v) {
    out << ",";
    if (v) out << *v;
  };
  for (const SequenceResult& r : ev.sequences) {
    if (r.ok)
      out << r.name << "," << r.pairs << "," << r.stats.rmse << "," << r.stats.mean << "," << r.stats.median << ","
          << r.stats.max << "," << r.scale << ",ok";
    else
      out << r.name << ",,,,,,,failed";
    if (ev.has_map) {
      if (r.map)
        out << "," << r.map->accuracy << "," << r.map->completion << "," << r.map->chamfer << ","
            << r.map->accuracy_rmse << "," << r.map->completion_rmse << "," << r.map->chamfer_rmse;
      else
        out << ",,,,,,";
    }
    if (ev.has_fps) {
      const base::RunStatsFile run = r.run.value_or(base::RunStatsFile{});
      const auto count = [&](const char* key, int64_t value) {
        return run.has(key) ? std::optional<double>(static_cast<double>(value)) : std::nullopt;
      };
      cell(count("frames", run.stats.frames));
      cell(count("keyframes", run.stats.keyframes));
      cell(run.fps);
    }
    out << "\n";
  }
  out << "avg,,";
  if (ev.succeeded) out << ev.mean_rmse;
  out << ",,,,," << ev.succeeded << "/" << ev.sequences.size();
  if (ev.has_map) {
    if (ev.map_succeeded)
      out << "," << ev.mean_accuracy << "," << ev.mean_completion << "," << ev.mean_chamfer << ",,,";
    else
      out << ",,,,,,";
  }
  if (ev.has_fps) {
    out << ",,,";
    if (ev.fps_count) out << ev.mean_fps;
  }
  out << "\n";
  if (ev.auc) {  // the AUC in the ATE column, its definition in the status column
    out << "auc,," << *ev.auc << ",,,,," << to_string(ev.auc_definition) << (ev.has_map ? ",,,,,," : "")
        << (ev.has_fps ? ",,," : "") << "\n";
  }
  return out.str();
}

}  // namespace fslam::eval
