// Pairing the poses of a reference and an estimate by time stamp (or by index).
//
// - evo's rule (default, `evo_ape` with `--t_max_diff`, default 0.01 s): for every stamp of the trajectory with
//   fewer poses (the estimate when both have as many), the nearest stamp of the other, accepted when
//   |Δt| <= max_diff; many-to-one is allowed. The offset is added to the estimate's stamps. Ties go to the earlier
//   stamp; on unsorted stamps the first minimum of a linear search is taken (both as evo's sync.py).
// - the TUM benchmark's associate.py: all pairs with |t_ref − (t_est + offset)| < max_diff (strict, default
//   0.02 s), taken greedily by increasing |Δt| (ties by stamp), each pose used at most once. As the tool reads
//   files into a dictionary, a repeated stamp keeps its last pose.
// Pairs come out in the order of the shorter trajectory (evo) or by reference stamp (TUM).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace fslam::eval {

enum class AssociationRule { kEvo, kTum, kIndex };

AssociationRule parse_association_rule(const std::string& name);  // "evo", "tum", "index"
std::string to_string(AssociationRule rule);

struct Association {
  std::vector<std::size_t> ref_indices;
  std::vector<std::size_t> est_indices;
  std::size_t size() const { return ref_indices.size(); }
};

// The default max_diff of a rule: 0.01 s (evo), 0.02 s (TUM), 0 (index).
double default_max_diff(AssociationRule rule);

Association associate_evo(const std::vector<double>& ref_stamps, const std::vector<double>& est_stamps,
                          double max_diff = 0.01, double est_offset = 0.0);
Association associate_tum(const std::vector<double>& ref_stamps, const std::vector<double>& est_stamps,
                          double max_diff = 0.02, double est_offset = 0.0);
// Index pairing (KITTI): both trajectories must have the same number of poses.
Association associate_by_index(std::size_t ref_size, std::size_t est_size);

}  // namespace fslam::eval
