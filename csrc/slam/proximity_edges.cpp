#include "fslam/slam/proximity_edges.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

#include "fslam/slam/frame_distance.h"

namespace fslam::slam {
namespace {

// Distances above this are not candidates at all (DROID-SLAM's 100 grid px).
constexpr double kMaxCandidateDistance = 100.0;

}  // namespace

std::vector<std::pair<int64_t, int64_t>> proximity_edges(const KeyframeBuffer& buffer, const FactorGraph& graph,
                                                         int64_t i_begin, int64_t j_begin,
                                                         const ProximityOptions& options, double beta,
                                                         int64_t max_edges, double reach) {
  const int64_t t = buffer.size();
  i_begin = std::max<int64_t>(i_begin, 0);
  j_begin = std::max<int64_t>(j_begin, 0);
  const int64_t rad = options.radius, nms = options.nms;

  // Candidates j ≤ i − radius (band edges cover the closer pairs).
  std::vector<int64_t> cand_i, cand_j;
  std::vector<int64_t> row_start;  // index of the first candidate of row i − i_begin
  for (int64_t i = i_begin; i < t; ++i) {
    row_start.push_back(static_cast<int64_t>(cand_i.size()));
    for (int64_t j = j_begin; j <= i - rad && j < i; ++j) {
      cand_i.push_back(i);
      cand_j.push_back(j);
    }
  }
  std::vector<double> distance(cand_i.size(), std::numeric_limits<double>::infinity());
  auto candidate_index = [&](int64_t i, int64_t j) -> int64_t {
    if (i < i_begin || i >= t || j < j_begin || j > i - rad || j >= i) return -1;
    return row_start[i - i_begin] + (j - j_begin);
  };
  if (!cand_i.empty()) {
    const at::Tensor d = frame_distance(buffer.poses(), buffer.disps(), buffer.intrinsics(),
                                        at::tensor(cand_i, at::kLong), at::tensor(cand_j, at::kLong), beta, true);
    const double* values = d.data_ptr<double>();
    for (size_t k = 0; k < cand_i.size(); ++k) {
      distance[k] = values[k] > kMaxCandidateDistance ? std::numeric_limits<double>::infinity() : values[k];
    }
    if (std::isfinite(reach)) {
      const at::Tensor full = frame_distance(buffer.poses(), buffer.disps(), buffer.intrinsics(),
                                             at::tensor(cand_i, at::kLong), at::tensor(cand_j, at::kLong), 1.0, true);
      const double* motion = full.data_ptr<double>();
      for (size_t k = 0; k < cand_i.size(); ++k) {
        if (!(motion[k] <= reach)) distance[k] = std::numeric_limits<double>::infinity();
      }
    }
  }
  auto suppress = [&](int64_t i, int64_t j) {
    const int64_t reach = std::max<int64_t>(std::min(std::abs(i - j) - 2, nms), 0);
    for (int64_t di = -nms; di <= nms; ++di) {
      for (int64_t dj = -nms; dj <= nms; ++dj) {
        if (std::abs(di) + std::abs(dj) > reach) continue;
        // A candidate is stored once with i > j; suppress it in either orientation.
        for (const auto& [a, b] : {std::pair{i + di, j + dj}, std::pair{j + dj, i + di}}) {
          const int64_t k = candidate_index(a, b);
          if (k >= 0) distance[k] = std::numeric_limits<double>::infinity();
        }
      }
    }
  };
  // Suppressed around the active and the inactive edges (DROID-SLAM add_proximity_factors: ii, ii_bad, ii_inac).
  for (const GraphEdge& e : graph.edges()) suppress(e.i, e.j);
  for (const InactiveEdge& e : graph.inactive()) suppress(e.i, e.j);

  std::vector<std::pair<int64_t, int64_t>> edges;
  std::set<std::pair<int64_t, int64_t>> chosen;
  // DROID-SLAM's budget counts its list `es`: every band edge, also one already in the graph, and the proximity edges
  // chosen so far; a pair is taken while that count is ≤ the budget (`if len(es) > self.max_factors: break`).
  int64_t counted = 0;
  auto push = [&](int64_t i, int64_t j) {
    ++counted;
    if (i == j || graph.contains(i, j) || !chosen.insert({i, j}).second) return;
    edges.emplace_back(i, j);
  };
  for (int64_t i = i_begin; i < t; ++i) {
    for (int64_t j = std::max<int64_t>(i - rad - 1, 0); j < i; ++j) {
      push(i, j);
      push(j, i);
      const int64_t k = candidate_index(i, j);
      if (k >= 0) distance[k] = std::numeric_limits<double>::infinity();
    }
  }
  std::vector<size_t> order(distance.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return distance[a] < distance[b]; });
  for (const size_t k : order) {
    if (!(distance[k] <= options.thresh)) continue;
    if (max_edges >= 0 && counted > max_edges) break;
    const int64_t i = cand_i[k], j = cand_j[k];
    push(i, j);
    push(j, i);
    suppress(i, j);
  }
  return edges;
}

}  // namespace fslam::slam
