#include "fslam/eval/trajectory_metrics.h"

#include <Eigen/Geometry>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

Eigen::Matrix3Xd positions_matrix(const base::Trajectory& t) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(t.size()));
  for (std::size_t i = 0; i < t.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = t.positions[i];
  return m;
}

double rotation_angle(const Eigen::Matrix3d& r) {
  // Robust angle of a rotation: atan2(‖vee(R − Rᵀ)‖/2, (tr R − 1)/2).
  const Eigen::Vector3d axis(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  return std::atan2(0.5 * axis.norm(), 0.5 * (r.trace() - 1.0));
}

Eigen::Matrix4d relative(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  Eigen::Matrix4d a_inv = Eigen::Matrix4d::Identity();
  a_inv.topLeftCorner<3, 3>() = a.topLeftCorner<3, 3>().transpose();
  a_inv.topRightCorner<3, 1>() = -a.topLeftCorner<3, 3>().transpose() * a.topRightCorner<3, 1>();
  return a_inv * b;
}

std::string number(double v) {
  std::ostringstream out;
  out << std::setprecision(12) << v;
  return out.str();
}

}  // namespace

void TrajectoryEvalOptions::check() const {
  FSLAM_CHECK(std::isfinite(est_offset), "trajectory evaluation: est_offset must be finite");
  FSLAM_CHECK(std::isfinite(max_diff), "trajectory evaluation: max_diff must be finite");
}

AteResult compute_ate(const base::Trajectory& ref, const base::Trajectory& est, const TrajectoryEvalOptions& options) {
  options.check();
  FSLAM_CHECK(!ref.empty(), "ATE: the reference trajectory ", ref.source, " is empty");
  FSLAM_CHECK(!est.empty(), "ATE: the estimated trajectory ", est.source, " is empty");
  AteResult r;
  r.alignment = options.alignment;
  r.ref_poses = ref.size();
  r.est_poses = est.size();
  r.association = options.association;
  if (!ref.has_stamps() || !est.has_stamps()) r.association = AssociationRule::kIndex;
  const double max_diff = options.max_diff < 0 ? default_max_diff(r.association) : options.max_diff;
  switch (r.association) {
    case AssociationRule::kEvo:
      r.pairs = associate_evo(ref.stamps, est.stamps, max_diff, options.est_offset);
      break;
    case AssociationRule::kTum:
      r.pairs = associate_tum(ref.stamps, est.stamps, max_diff, options.est_offset);
      break;
    case AssociationRule::kIndex:
      r.pairs = associate_by_index(ref.size(), est.size());
      break;
  }
  r.ref = ref.subset(r.pairs.ref_indices);
  base::Trajectory est_pairs = est.subset(r.pairs.est_indices);
  const Eigen::Matrix3Xd p_ref = positions_matrix(r.ref);
  const Eigen::Matrix3Xd p_est = positions_matrix(est_pairs);
  r.transform = fit_alignment(p_est, p_ref, options.alignment, options.n_align);
  const Eigen::Quaterniond rotation(r.transform.rotation);
  r.est = est_pairs;
  r.errors.resize(r.ref.size());
  for (std::size_t i = 0; i < r.est.size(); ++i) {
    r.est.positions[i] = r.transform.apply(est_pairs.positions[i]);
    r.est.orientations[i] = (rotation * est_pairs.orientations[i]).normalized();
    r.errors[i] = (r.ref.positions[i] - r.est.positions[i]).norm();
  }
  r.stats = compute_statistics(r.errors);
  return r;
}

DeltaUnit parse_delta_unit(const std::string& name) {
  if (name == "f" || name == "frames") return DeltaUnit::kFrames;
  if (name == "m" || name == "meters") return DeltaUnit::kMeters;
  if (name == "d" || name == "degrees") return DeltaUnit::kDegrees;
  throw Error("unknown RPE delta unit '" + name + "' (expected f, m or d)");
}

void RpeOptions::check() const {
  FSLAM_CHECK(std::isfinite(delta) && delta > 0, "RPE: delta must be > 0, got ", delta);
  if (unit == DeltaUnit::kFrames) {
    FSLAM_CHECK(delta == std::floor(delta), "RPE: delta in frames must be an integer, got ", delta);
  }
  if (unit == DeltaUnit::kDegrees) FSLAM_CHECK(delta <= 180, "RPE: delta in degrees must be <= 180, got ", delta);
  FSLAM_CHECK(rel_tolerance >= 0, "RPE: rel_tolerance must be >= 0");
}

RpeResult compute_rpe(const base::Trajectory& ref, const base::Trajectory& est, const RpeOptions& options) {
  options.check();
  FSLAM_CHECK(ref.size() == est.size(), "RPE: the associated trajectories differ in size (", ref.size(), " vs ",
              est.size(), ")");
  FSLAM_CHECK(ref.size() >= 2, "RPE: needs at least 2 associated poses, got ", ref.size());
  const std::size_t n = est.size();
  std::vector<Eigen::Matrix4d> q(n), p(n);
  for (std::size_t i = 0; i < n; ++i) {
    q[i] = ref.matrix(i);
    p[i] = est.matrix(i);
  }
  // Pairs are chosen on the estimate's poses (evo's default).
  const std::vector<Eigen::Matrix4d>& poses = p;
  RpeResult r;
  if (options.unit == DeltaUnit::kFrames) {
    const std::size_t delta = static_cast<std::size_t>(options.delta);
    if (options.all_pairs) {
      for (std::size_t i = 0; i + delta < n; ++i) r.pairs.emplace_back(i, i + delta);
    } else {
      for (std::size_t i = 0; i + delta < n; i += delta) r.pairs.emplace_back(i, i + delta);
    }
  } else if (options.unit == DeltaUnit::kMeters) {
    if (options.all_pairs) {
      std::vector<double> acc(n, 0.0);
      for (std::size_t i = 1; i < n; ++i)
        acc[i] = acc[i - 1] + (poses[i - 1].topRightCorner<3, 1>() - poses[i].topRightCorner<3, 1>()).norm();
      const double tol = options.delta * options.rel_tolerance;
      for (std::size_t i = 0; i + 1 < n; ++i) {
        std::size_t best = i + 1;
        double best_diff = std::numeric_limits<double>::infinity();
        for (std::size_t j = i + 1; j < n; ++j) {
          const double d = std::abs(acc[j] - acc[i] - options.delta);
          if (d < best_diff) {
            best_diff = d;
            best = j;
          }
        }
        if (best_diff <= tol) r.pairs.emplace_back(i, best);
      }
    } else {
      std::size_t start = 0;
      double path = 0;
      for (std::size_t i = 1; i < n; ++i) {
        path += (poses[i].topRightCorner<3, 1>() - poses[i - 1].topRightCorner<3, 1>()).norm();
        if (path >= options.delta) {
          r.pairs.emplace_back(start, i);
          start = i;
          path = 0;
        }
      }
    }
  } else {
    FSLAM_CHECK(!options.all_pairs, "RPE: all_pairs with a delta in degrees is not supported");
    const double delta = options.delta * M_PI / 180.0;
    double accumulated = 0;
    std::size_t start = 0;
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const Eigen::Matrix3d rel = poses[i].topLeftCorner<3, 3>().transpose() * poses[i + 1].topLeftCorner<3, 3>();
      accumulated += rotation_angle(rel);
      if (accumulated >= delta) {
        r.pairs.emplace_back(start, i + 1);
        accumulated = 0;
        start = i + 1;
      }
    }
  }
  FSLAM_CHECK(!r.pairs.empty(), "RPE: delta ", options.delta, " produced no pose pairs among ", n,
              " poses; try a smaller delta");
  for (const auto& [i, j] : r.pairs) {
    const Eigen::Matrix4d e = relative(relative(q[i], q[j]), relative(p[i], p[j]));
    r.translation_errors.push_back(e.topRightCorner<3, 1>().norm());
    r.rotation_errors_deg.push_back(rotation_angle(e.topLeftCorner<3, 3>()) * 180.0 / M_PI);
  }
  r.translation = compute_statistics(r.translation_errors);
  r.rotation_deg = compute_statistics(r.rotation_errors_deg);
  return r;
}

std::string format_ate_report(const AteResult& result) {
  std::ostringstream out;
  out << "APE w.r.t. translation part (m), " << result.ref_poses << " reference / " << result.est_poses
      << " estimated poses\n";
  out << "association " << to_string(result.association) << "\n";
  out << "alignment " << to_string(result.alignment) << "\n";
  out << "pairs " << result.pairs.size() << "\n";
  if (result.alignment == Alignment::kSim3 || result.alignment == Alignment::kScale)
    out << "scale " << number(result.transform.scale) << "\n";
  for (const auto& [name, value] : result.stats.named()) out << name << " " << number(value) << "\n";
  return out.str();
}

std::string format_ate_json(const AteResult& result) {
  std::ostringstream out;
  out << "{\"metric\": \"ape_translation_m\", \"association\": \"" << to_string(result.association)
      << "\", \"alignment\": \"" << to_string(result.alignment) << "\", \"ref_poses\": " << result.ref_poses
      << ", \"est_poses\": " << result.est_poses << ", \"pairs\": " << result.pairs.size()
      << ", \"scale\": " << number(result.transform.scale);
  for (const auto& [name, value] : result.stats.named()) out << ", \"" << name << "\": " << number(value);
  out << "}\n";
  return out.str();
}

}  // namespace fslam::eval
