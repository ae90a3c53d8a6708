// Cross-check against the standard tool itself: our ATE / RPE against evo's Python API on generated trajectory
// pairs (noise, scale, stamp jitter, dropped, duplicated and swapped stamps) and on the real files of
// ../shared/data/trajectories. Skipped (never passed) when evo is not installed: set FSLAM_PYTHON to a Python with
// evo, default ~/.cache/fslam/venv/bin/python.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "base_test_support.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/eval/trajectory_metrics.h"

namespace fslam::eval {
namespace {

using base::testing::make_temp_dir;
using base::testing::trajectories_dir;
using base::testing::write_file;

std::string python_with_evo() {
  std::string python;
  if (const char* env = std::getenv("FSLAM_PYTHON")) {
    python = env;
  } else if (const char* home = std::getenv("HOME")) {
    python = std::string(home) + "/.cache/fslam/venv/bin/python";
  }
  if (python.empty() || !std::filesystem::exists(python)) return "";
  const std::string probe = "'" + python + "' -c 'import evo.core.sync, evo.tools.file_interface' >/dev/null 2>&1";
  return std::system(probe.c_str()) == 0 ? python : "";
}

// Reads cases "format ref est align max_diff rpe" and writes per case: pairs, sums of the paired stamps, scale,
// the 7 APE statistics, and (rpe = 1) RPE translation rmse/max and rotation-angle rmse/max for delta 1 frame, and
// the pair count and translation rmse for delta 0.5 m of path.
constexpr const char* kEvoScript = R"PY(
import copy, sys, logging
logging.disable(logging.CRITICAL)
from evo.core import sync, metrics
from evo.tools import file_interface as fi
out = open(sys.argv[2], "w")
for line in open(sys.argv[1]):
    fmt, ref_path, est_path, align, max_diff, rpe = line.split()
    if fmt == "kitti":
        ref = fi.read_kitti_poses_file(ref_path); est = fi.read_kitti_poses_file(est_path)
        s_ref = s_est = 0.0
    else:
        ref = fi.read_euroc_csv_trajectory(ref_path) if fmt == "euroc" else fi.read_tum_trajectory_file(ref_path)
        est = fi.read_tum_trajectory_file(est_path)
        ref, est = sync.associate_trajectories(ref, est, max_diff=float(max_diff))
        s_ref = float(ref.timestamps.sum()); s_est = float(est.timestamps.sum())
    scale = 1.0
    if align != "none":
        _, _, scale = est.align(ref, correct_scale=(align == "sim3"), correct_only_scale=(align == "scale"))
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((ref, est))
    st = ape.get_all_statistics()
    vals = [ref.num_poses, s_ref, s_est, scale] + [st[k] for k in ("rmse", "mean", "median", "std", "min", "max", "sse")]
    if rpe == "1":
        for rel in (metrics.PoseRelation.translation_part, metrics.PoseRelation.rotation_angle_deg):
            r = metrics.RPE(rel, delta=1, delta_unit=metrics.Unit.frames)
            r.process_data((ref, est))
            vals += [r.get_statistic(metrics.StatisticsType.rmse), r.get_statistic(metrics.StatisticsType.max)]
        r = metrics.RPE(metrics.PoseRelation.translation_part, delta=0.5, delta_unit=metrics.Unit.meters)
        r.process_data((ref, est))
        vals += [len(r.error), r.get_statistic(metrics.StatisticsType.rmse)]
    out.write(" ".join(repr(float(v)) for v in vals) + "\n")
)PY";

struct Case {
  std::string format, ref, est;
  Alignment alignment;
  double max_diff;
  bool rpe;
};

Eigen::Quaterniond orientation_at(double t, const Eigen::Vector3d& w) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(w.x() * std::sin(t), Eigen::Vector3d::UnitX()) *
                            Eigen::AngleAxisd(w.y() * t, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(w.z() * std::cos(0.5 * t), Eigen::Vector3d::UnitZ()));
}

// Reference and estimate of one generated case, written as TUM files.
void generate_case(int k, const std::filesystem::path& dir, std::mt19937& rng, Case& c) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g;
  const double t0 = k % 2 ? 1.3e9 + 1000.0 * k : 10.0 * k;
  const double dt = k % 3 == 0 ? 0.01 : 0.0333;
  const int n = 200 + 40 * k;
  const Eigen::Vector3d freq(0.3 + 0.1 * u(rng), 0.5 + 0.1 * u(rng), 0.2 + 0.05 * u(rng));
  const Eigen::Vector3d amp(1.0 + u(rng), 0.5 + 0.3 * u(rng), 0.3);
  const Eigen::Vector3d w(0.3 * u(rng), 0.2, 0.5 * u(rng));
  // Similarity that maps reference to estimate coordinates (the estimate's gauge) and the noise level.
  const double scale = std::exp(0.7 * u(rng));
  const Eigen::Matrix3d rotation = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  const Eigen::Vector3d translation(u(rng), u(rng), u(rng));
  const double noise = 0.005 + 0.01 * (k % 4);
  const bool est_denser = k % 4 == 1;  // exercises the other branch of evo's rule
  base::Trajectory ref, est;
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * dt + 0.002 * u(rng);
    const double s = t - t0;
    const Eigen::Vector3d p(amp.x() * std::sin(freq.x() * s), amp.y() * std::cos(freq.y() * s), amp.z() * s);
    const Eigen::Quaterniond q = orientation_at(s, w);
    const bool drop_ref = est_denser && i % 2 == 1;
    if (!drop_ref) ref.push_back(t, p, q);
    // The estimate: drop ~15 %, jitter its stamps by up to ±12 ms (some then miss at 0.01 s), noise in position
    // and orientation, duplicate ~2 % of the stamps with a different pose.
    if (!est_denser && u(rng) < -0.7) continue;
    const int copies = u(rng) > 0.96 ? 2 : 1;
    const double t_est = t + 0.012 * u(rng);
    for (int copy = 0; copy < copies; ++copy) {
      const Eigen::Vector3d p_noisy = p + noise * Eigen::Vector3d(g(rng), g(rng), g(rng));
      const Eigen::Quaterniond dq(
          Eigen::AngleAxisd(0.01 * g(rng), Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized()));
      est.push_back(t_est, scale * (rotation * p_noisy) + translation,
                    (Eigen::Quaterniond(rotation) * q * dq).normalized());
    }
  }
  // Jitter can reorder neighbouring estimate stamps; sort them, except in one case that keeps a swap (evo's linear
  // search path, taken when the longer trajectory is unsorted).
  std::vector<std::size_t> order(est.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return est.stamps[a] < est.stamps[b]; });
  est = est.subset(order);
  if (k == 5) std::swap(est.stamps[10], est.stamps[11]);
  c.format = "tum";
  c.ref = (dir / ("ref_" + std::to_string(k) + ".txt")).string();
  c.est = (dir / ("est_" + std::to_string(k) + ".txt")).string();
  base::write_tum_trajectory(c.ref, ref);
  base::write_tum_trajectory(c.est, est);
  const Alignment alignments[] = {Alignment::kSim3, Alignment::kSE3, Alignment::kNone, Alignment::kScale};
  c.alignment = alignments[k % 4];
  c.max_diff = k == 7 ? 0.02 : 0.01;
  c.rpe = true;
}

std::vector<double> parse_line(const std::string& line) {
  std::istringstream in(line);
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

void expect_close(double ours, double evo, double rel, const char* what) {
  EXPECT_NEAR(ours, evo, rel * std::max(1.0, std::abs(evo))) << what;
}

TEST(EvoCrossCheck, AteAndRpeAgreeWithEvoOnGeneratedAndRealTrajectories) {
  const std::string python = python_with_evo();
  if (python.empty()) GTEST_SKIP() << "evo not available (set FSLAM_PYTHON to a Python with evo installed)";
  const auto dir = make_temp_dir("evo");
  std::mt19937 rng(20261212);
  std::vector<Case> cases;
  for (int k = 0; k < 12; ++k) {
    Case c;
    generate_case(k, dir, rng, c);
    cases.push_back(c);
  }
  const auto real = trajectories_dir();
  const std::pair<const char*, const char*> tum_pairs[] = {
      {"freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-ORB_kf_mono.txt"},
      {"freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt"},
      {"freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam_drift.txt"},
      {"fr2_desk_groundtruth.txt", "fr2_desk_ORB.txt"},
      {"fr2_desk_groundtruth.txt", "fr2_desk_ORB_kf_mono.txt"},
      {"fr1_desk2-groundtruth-subsampled.txt", "fr1_desk2-vo-estimate.txt"}};
  // RPE (slow in evo: ~0.5 ms a pair) on one real pair per alignment only.
  for (const auto& [r, e] : tum_pairs) {
    for (Alignment a : {Alignment::kSE3, Alignment::kSim3})
      cases.push_back({"tum", (real / r).string(), (real / e).string(), a, 0.01, false});
  }
  // EuRoC ground truth (body frame, as evo reads it) against an estimate with 4 duplicated stamps.
  for (Alignment a : {Alignment::kSE3, Alignment::kSim3})
    cases.push_back({"euroc", (real / "V102_groundtruth.csv").string(), (real / "V102.txt").string(), a, 0.01,
                     a == Alignment::kSim3});
  // KITTI: index pairs. RPE is not compared there: evo keeps the files' slightly non-orthonormal rotations.
  for (const char* e : {"KITTI_00_ORB.txt", "KITTI_00_SPTAM.txt"})
    cases.push_back({"kitti", (real / "KITTI_00_gt.txt").string(), (real / e).string(), Alignment::kSim3, 0.0, false});

  std::ostringstream list;
  for (const Case& c : cases)
    list << c.format << ' ' << c.ref << ' ' << c.est << ' ' << to_string(c.alignment) << ' ' << c.max_diff << ' '
         << (c.rpe ? 1 : 0) << '\n';
  write_file(dir / "cases.txt", list.str());
  write_file(dir / "evo_check.py", kEvoScript);
  const std::string command = "'" + python + "' '" + (dir / "evo_check.py").string() + "' '" +
                              (dir / "cases.txt").string() + "' '" + (dir / "evo.txt").string() + "'";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream in(dir / "evo.txt");
  std::string line;
  std::size_t index = 0;
  for (; std::getline(in, line) && index < cases.size(); ++index) {
    const Case& c = cases[index];
    SCOPED_TRACE(c.est + " " + to_string(c.alignment));
    const std::vector<double> evo = parse_line(line);
    ASSERT_EQ(evo.size(), c.rpe ? 17u : 11u) << line;
    base::TrajectoryReadOptions read;
    read.strict_tum = true;
    const base::Trajectory ref = base::read_trajectory(c.ref, read);
    const base::Trajectory est = base::read_trajectory(c.est, read);
    TrajectoryEvalOptions options;
    options.alignment = c.alignment;
    if (c.format != "kitti") options.max_diff = c.max_diff;
    const AteResult ours = compute_ate(ref, est, options);
    ASSERT_EQ(static_cast<double>(ours.pairs.size()), evo[0]);
    double sum_ref = 0, sum_est = 0;
    for (std::size_t i = 0; i < ours.ref.stamps.size(); ++i) sum_ref += ours.ref.stamps[i];
    for (std::size_t i = 0; i < ours.est.stamps.size(); ++i) sum_est += ours.est.stamps[i];
    // Same poses paired: the sums of the paired stamps agree (up to summation order).
    expect_close(sum_ref, evo[1], 1e-14, "paired reference stamps");
    expect_close(sum_est, evo[2], 1e-14, "paired estimate stamps");
    // Different SVD and summation order than numpy: agreement to ~1e-12 relative; 1e-9 is asserted.
    expect_close(ours.transform.scale, evo[3], 1e-9, "scale");
    const auto named = ours.stats.named();
    for (std::size_t s = 0; s < named.size(); ++s)
      expect_close(named[s].second, evo[4 + s], 1e-9, named[s].first.c_str());
    if (c.rpe) {
      const RpeResult rpe = compute_rpe(ours.ref, ours.est);
      expect_close(rpe.translation.rmse, evo[11], 1e-9, "rpe translation rmse");
      expect_close(rpe.translation.max, evo[12], 1e-9, "rpe translation max");
      expect_close(rpe.rotation_deg.rmse, evo[13], 1e-7, "rpe rotation rmse (deg)");
      expect_close(rpe.rotation_deg.max, evo[14], 1e-7, "rpe rotation max (deg)");
      RpeOptions metres;
      metres.delta = 0.5;
      metres.unit = DeltaUnit::kMeters;
      const RpeResult rpe_m = compute_rpe(ours.ref, ours.est, metres);
      EXPECT_EQ(static_cast<double>(rpe_m.pairs.size()), evo[15]);
      expect_close(rpe_m.translation.rmse, evo[16], 1e-9, "rpe translation rmse, delta 0.5 m");
    }
  }
  EXPECT_EQ(index, cases.size()) << "evo gave fewer result lines than cases";
  if (!HasFailure()) std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fslam::eval
