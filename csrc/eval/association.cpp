#include "fslam/eval/association.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

// evo's matching_time_indices: for each of `stamps_1`, the best match in `stamps_2` (+ offset_2).
void match_nearest(const std::vector<double>& stamps_1, std::vector<double> stamps_2, double max_diff, double offset_2,
                   std::vector<std::size_t>& out_1, std::vector<std::size_t>& out_2) {
  for (double& s : stamps_2) s += offset_2;
  if (stamps_2.empty()) return;
  const bool sorted = std::is_sorted(stamps_2.begin(), stamps_2.end());
  if (!sorted) {
    for (std::size_t i = 0; i < stamps_1.size(); ++i) {
      std::size_t best = 0;
      double best_diff = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < stamps_2.size(); ++j) {
        const double d = std::abs(stamps_2[j] - stamps_1[i]);
        if (d < best_diff) {
          best_diff = d;
          best = j;
        }
      }
      if (best_diff <= max_diff) {
        out_1.push_back(i);
        out_2.push_back(best);
      }
    }
    return;
  }
  const std::size_t n = stamps_2.size();
  for (std::size_t i = 0; i < stamps_1.size(); ++i) {
    const double s = stamps_1[i];
    if (s < stamps_2.front() - max_diff || s > stamps_2.back() + max_diff) continue;
    std::size_t idx =
        static_cast<std::size_t>(std::upper_bound(stamps_2.begin(), stamps_2.end(), s) - stamps_2.begin());
    if (idx >= n) idx = n - 1;
    const double diff_ub = stamps_2[idx] - s;
    const double diff_lb = idx > 0 ? s - stamps_2[idx - 1] : std::numeric_limits<double>::infinity();
    std::size_t best;
    if (diff_ub <= max_diff && diff_ub < diff_lb) {
      best = idx;
    } else if (diff_lb <= max_diff && diff_lb <= diff_ub) {
      best = idx - 1;
    } else {
      continue;
    }
    out_1.push_back(i);
    out_2.push_back(best);
  }
}

void check_stamps(const std::vector<double>& stamps, const char* name) {
  FSLAM_CHECK(!stamps.empty(), "association: the ", name, " trajectory has no time stamps");
  for (double s : stamps) FSLAM_CHECK(std::isfinite(s), "association: non-finite stamp in the ", name, " trajectory");
}

}  // namespace

AssociationRule parse_association_rule(const std::string& name) {
  if (name == "evo") return AssociationRule::kEvo;
  if (name == "tum") return AssociationRule::kTum;
  if (name == "index") return AssociationRule::kIndex;
  throw Error("unknown association rule '" + name + "' (expected evo, tum or index)");
}

std::string to_string(AssociationRule rule) {
  switch (rule) {
    case AssociationRule::kEvo:
      return "evo";
    case AssociationRule::kTum:
      return "tum";
    case AssociationRule::kIndex:
      return "index";
  }
  return "?";
}

double default_max_diff(AssociationRule rule) {
  switch (rule) {
    case AssociationRule::kEvo:
      return 0.01;
    case AssociationRule::kTum:
      return 0.02;
    case AssociationRule::kIndex:
      return 0.0;
  }
  return 0.0;
}

Association associate_evo(const std::vector<double>& ref_stamps, const std::vector<double>& est_stamps, double max_diff,
                          double est_offset) {
  check_stamps(ref_stamps, "reference");
  check_stamps(est_stamps, "estimated");
  FSLAM_CHECK(max_diff >= 0, "associate_evo: max_diff must be >= 0, got ", max_diff);
  Association a;
  const bool est_longer = est_stamps.size() > ref_stamps.size();
  if (est_longer) {
    match_nearest(ref_stamps, est_stamps, max_diff, est_offset, a.ref_indices, a.est_indices);
  } else {
    match_nearest(est_stamps, ref_stamps, max_diff, -est_offset, a.est_indices, a.ref_indices);
  }
  FSLAM_CHECK(a.size() > 0, "association: no matching time stamps between the reference (", ref_stamps.size(),
              " poses, ", ref_stamps.front(), " .. ", ref_stamps.back(), " s) and the estimate (", est_stamps.size(),
              " poses, ", est_stamps.front(), " .. ", est_stamps.back(), " s) with max_diff ", max_diff,
              " s and offset ", est_offset, " s");
  return a;
}

Association associate_tum(const std::vector<double>& ref_stamps, const std::vector<double>& est_stamps, double max_diff,
                          double est_offset) {
  check_stamps(ref_stamps, "reference");
  check_stamps(est_stamps, "estimated");
  FSLAM_CHECK(max_diff >= 0, "associate_tum: max_diff must be >= 0, got ", max_diff);
  // Dictionary semantics: one entry per distinct stamp, the last pose wins; keys in increasing order.
  std::map<double, std::size_t> first, second;
  for (std::size_t i = 0; i < ref_stamps.size(); ++i) first[ref_stamps[i]] = i;
  for (std::size_t j = 0; j < est_stamps.size(); ++j) second[est_stamps[j]] = j;
  std::vector<double> second_keys;
  second_keys.reserve(second.size());
  for (const auto& [stamp, index] : second) second_keys.push_back(stamp);
  // Candidates (|Δt|, a, b): only b with |a − (b + offset)| < max_diff, found by a sorted window.
  std::vector<std::tuple<double, double, double>> candidates;
  for (const auto& [a, ia] : first) {
    const double lo = a - est_offset - max_diff;
    auto it = std::lower_bound(second_keys.begin(), second_keys.end(), lo);
    // Step back one in case rounding of `lo` excluded a valid neighbour.
    if (it != second_keys.begin()) --it;
    for (; it != second_keys.end(); ++it) {
      const double b = *it;
      const double diff = std::abs(a - (b + est_offset));
      if (diff < max_diff) candidates.emplace_back(diff, a, b);
      if (b + est_offset > a + max_diff) break;
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::map<double, double> matches;  // a → b
  std::map<double, bool> used_b;
  for (const auto& [diff, a, b] : candidates) {
    if (matches.count(a) || used_b.count(b)) continue;
    matches[a] = b;
    used_b[b] = true;
  }
  Association out;
  for (const auto& [a, b] : matches) {
    out.ref_indices.push_back(first[a]);
    out.est_indices.push_back(second[b]);
  }
  FSLAM_CHECK(out.size() > 0, "association (TUM rule): no stamps of the reference and the estimate closer than ",
              max_diff, " s (offset ", est_offset, " s)");
  return out;
}

Association associate_by_index(std::size_t ref_size, std::size_t est_size) {
  FSLAM_CHECK(ref_size == est_size, "index association: the reference has ", ref_size, " poses, the estimate ",
              est_size, " (KITTI-style files must have one pose per frame in both)");
  FSLAM_CHECK(ref_size > 0, "index association: empty trajectories");
  Association a;
  for (std::size_t i = 0; i < ref_size; ++i) {
    a.ref_indices.push_back(i);
    a.est_indices.push_back(i);
  }
  return a;
}

}  // namespace fslam::eval
