#include "system_layout.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <map>

#include "fslam/device/host_read.h"
#include "fslam/device/upload.h"
#include "fslam/util/check.h"

namespace fslam::ba {

at::Tensor long_tensor(const std::vector<int64_t>& values, const at::Device& device) {
  return device::upload(at::tensor(values, at::TensorOptions().dtype(at::kLong)), device);
}

std::vector<int64_t> block_rows(const std::vector<std::pair<int64_t, int64_t>>& blocks, bool first) {
  std::vector<int64_t> out;
  out.reserve(blocks.size());
  for (const auto& block : blocks) out.push_back(first ? block.first : block.second);
  return out;
}

SystemLayout make_layout(const at::Tensor& ii, const at::Tensor& jj, int64_t num_frames, int64_t fixed_poses,
                         bool geometry, bool motion_only) {
  FSLAM_CHECK(ii.dim() == 1 && jj.dim() == 1 && ii.size(0) == jj.size(0), "ii and jj must be [E], got ", ii.sizes(),
              " and ", jj.sizes());
  FSLAM_CHECK(num_frames >= 1 && fixed_poses >= 0, "num_frames must be ≥ 1 and fixed_poses ≥ 0");
  // Both edge lists in one read (a synchronisation on a GPU).
  const at::Tensor edges_cpu = device::read_to_host(at::stack({ii.to(at::kLong), jj.to(at::kLong)}), at::kLong);
  const int64_t edges = ii.size(0);
  const int64_t* pi = edges_cpu.data_ptr<int64_t>();
  const int64_t* pj = pi + edges;
  SystemLayout layout;
  layout.num_frames = num_frames;
  layout.fixed_poses = fixed_poses;
  layout.num_poses = std::max<int64_t>(num_frames - fixed_poses, 0);
  auto pose_of = [&](int64_t frame) { return frame >= fixed_poses ? frame - fixed_poses : -1; };

  std::map<std::pair<int64_t, int64_t>, int64_t> s_map, e_map;
  for (int64_t e = 0; e < edges; ++e) {
    FSLAM_CHECK(pi[e] >= 0 && pi[e] < num_frames && pj[e] >= 0 && pj[e] < num_frames, "edge ", e, " (", pi[e], ", ",
                pj[e], ") has a frame outside [0, ", num_frames, ")");
    FSLAM_CHECK(pi[e] != pj[e], "edge ", e, " links frame ", pi[e], " to itself (ii == jj is not allowed)");
    const int64_t ki = pose_of(pi[e]), kj = pose_of(pj[e]);
    if (ki >= 0) {
      s_map[{ki, ki}] = 0;
      if (!motion_only) e_map[{ki, pi[e]}] = 0;
    }
    if (kj >= 0) {
      s_map[{kj, kj}] = 0;
      if (!motion_only) e_map[{kj, pi[e]}] = 0;
    }
    if (ki >= 0 && kj >= 0) {
      s_map[{ki, kj}] = 0;
      s_map[{kj, ki}] = 0;
    }
    if (geometry && !motion_only) {
      if (ki >= 0) e_map[{ki, pj[e]}] = 0;
      if (kj >= 0) e_map[{kj, pj[e]}] = 0;
    }
  }
  // E blocks grouped by frame; every ordered pair within a frame fills S.
  std::vector<std::vector<int64_t>> blocks_of_frame(num_frames);
  int64_t index = 0;
  for (auto& [key, value] : e_map) {
    value = index++;
    layout.e_blocks.push_back(key);
    blocks_of_frame[key.second].push_back(value);
  }
  for (const auto& blocks : blocks_of_frame) {
    for (int64_t a : blocks) {
      for (int64_t b : blocks) s_map[{layout.e_blocks[a].first, layout.e_blocks[b].first}] = 0;
    }
  }
  index = 0;
  for (auto& [key, value] : s_map) {
    value = index++;
    layout.s_blocks.push_back(key);
  }
  auto s_index = [&](int64_t k, int64_t l) { return (k >= 0 && l >= 0) ? s_map.at({k, l}) : int64_t{-1}; };
  for (int64_t e = 0; e < edges; ++e) {
    const int64_t ki = pose_of(pi[e]), kj = pose_of(pj[e]);
    layout.edge_pose_i.push_back(ki);
    layout.edge_pose_j.push_back(kj);
    layout.edge_s_ii.push_back(s_index(ki, ki));
    layout.edge_s_ij.push_back(s_index(ki, kj));
    layout.edge_s_ji.push_back(s_index(kj, ki));
    layout.edge_s_jj.push_back(s_index(kj, kj));
    const bool coupled = !motion_only;
    layout.edge_e_i.push_back(coupled && ki >= 0 ? e_map.at({ki, pi[e]}) : -1);
    layout.edge_e_j.push_back(coupled && kj >= 0 ? e_map.at({kj, pi[e]}) : -1);
    layout.edge_frame_i.push_back(pi[e]);
    layout.edge_frame_j.push_back(pj[e]);
    layout.edge_e_sample_i.push_back(coupled && geometry && ki >= 0 ? e_map.at({ki, pj[e]}) : -1);
    layout.edge_e_sample_j.push_back(coupled && geometry && kj >= 0 ? e_map.at({kj, pj[e]}) : -1);
  }
  for (const auto& blocks : blocks_of_frame) {
    const int64_t first = static_cast<int64_t>(layout.pair_a.size()), count = static_cast<int64_t>(blocks.size());
    for (int64_t ia = 0; ia < count; ++ia) {
      for (int64_t ib = 0; ib < count; ++ib) {
        const int64_t a = blocks[ia], b = blocks[ib];
        layout.pair_a.push_back(a);
        layout.pair_b.push_back(b);
        layout.pair_s.push_back(s_map.at({layout.e_blocks[a].first, layout.e_blocks[b].first}));
        layout.pair_mirror.push_back(first + ib * count + ia);
      }
    }
  }
  return layout;
}

}  // namespace fslam::ba
