// Absolute and relative trajectory error (ATE / RPE) of an estimate against a reference, as `evo_ape` / `evo_rpe`.
//
// ATE: associate (association.h), fit the alignment on the associated positions (umeyama.h), apply it to the
// estimate (x ↦ s·R·x + t; orientations ↦ R·q), error_i = ‖p_ref,i − p'_est,i‖ in metres.
// RPE: on the associated, aligned poses, for pairs (i, j) chosen by a delta in frames, metres of reference path or
// degrees of accumulated reference rotation, E = (Q_i⁻¹ Q_j)⁻¹ (P_i⁻¹ P_j); translation error ‖t(E)‖, rotation
// error the angle of R(E) in degrees (evo's translation_part / rotation_angle_deg).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "fslam/base/trajectory.h"
#include "fslam/eval/association.h"
#include "fslam/eval/statistics.h"
#include "fslam/eval/umeyama.h"

namespace fslam::eval {

struct TrajectoryEvalOptions {
  Alignment alignment = Alignment::kSim3;               // monocular protocol (DESIGN.md §7)
  AssociationRule association = AssociationRule::kEvo;  // kIndex is used automatically when a file has no stamps
  double max_diff = -1;                                 // seconds; < 0: the rule's default (0.01 evo, 0.02 TUM)
  double est_offset = 0;                                // seconds added to the estimate's stamps
  int n_align = -1;                                     // align on the first n pairs only; < 0: all pairs

  void check() const;
};

// The associated, aligned pair and its ATE.
struct AteResult {
  AssociationRule association = AssociationRule::kEvo;
  Alignment alignment = Alignment::kSim3;
  std::size_t ref_poses = 0, est_poses = 0;
  Association pairs;
  Similarity3 transform;       // est → ref
  base::Trajectory ref;        // associated reference poses
  base::Trajectory est;        // associated estimated poses after the alignment
  std::vector<double> errors;  // per pair, metres
  ErrorStatistics stats;
};

AteResult compute_ate(const base::Trajectory& ref, const base::Trajectory& est,
                      const TrajectoryEvalOptions& options = {});

enum class DeltaUnit { kFrames, kMeters, kDegrees };
DeltaUnit parse_delta_unit(const std::string& name);  // "f"/"frames", "m"/"meters", "d"/"degrees"

struct RpeOptions {
  double delta = 1;  // frames (an integer), metres, or degrees
  DeltaUnit unit = DeltaUnit::kFrames;
  bool all_pairs = false;      // every start pose instead of consecutive, non-overlapping segments
  double rel_tolerance = 0.1;  // all_pairs in metres: accept |path − delta| <= rel_tolerance · delta
  void check() const;
};

struct RpeResult {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  // indices into the associated poses
  std::vector<double> translation_errors;                  // metres
  std::vector<double> rotation_errors_deg;                 // degrees
  ErrorStatistics translation, rotation_deg;
};

// `ref` and `est` already associated (same size, pose i ↔ pose i), e.g. AteResult::ref / AteResult::est.
RpeResult compute_rpe(const base::Trajectory& ref, const base::Trajectory& est, const RpeOptions& options = {});

// evo-like text: "pairs N", "alignment sim3", "scale s" (Sim(3)/scale only), then "name value" per statistic,
// values with 12 significant digits.
std::string format_ate_report(const AteResult& result);
// The same as one JSON object.
std::string format_ate_json(const AteResult& result);

}  // namespace fslam::eval
