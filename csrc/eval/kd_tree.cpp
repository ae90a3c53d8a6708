#include "fslam/eval/kd_tree.h"

#include <algorithm>
#include <limits>

namespace fslam::eval {

KdTree3::KdTree3(std::vector<Eigen::Vector3d> points) : points_(std::move(points)) {
  order_.resize(points_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = i;
  if (!points_.empty()) build(0, points_.size());
}

int KdTree3::build(std::size_t begin, std::size_t end) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back({begin, end, -1, 0.0, -1, -1});
  if (end - begin <= kLeafSize) return id;
  // Split along the axis of largest extent at the median.
  Eigen::Vector3d lo = points_[order_[begin]], hi = lo;
  for (std::size_t i = begin; i < end; ++i) {
    lo = lo.cwiseMin(points_[order_[i]]);
    hi = hi.cwiseMax(points_[order_[i]]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  if (hi(axis) == lo(axis)) return id;  // all points equal: keep one leaf
  const std::size_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + static_cast<std::ptrdiff_t>(begin),
                   order_.begin() + static_cast<std::ptrdiff_t>(mid), order_.begin() + static_cast<std::ptrdiff_t>(end),
                   [&](std::size_t a, std::size_t b) { return points_[a](axis) < points_[b](axis); });
  const double split = points_[order_[mid]](axis);
  const int left = build(begin, mid);
  const int right = build(mid, end);
  nodes_[static_cast<std::size_t>(id)].axis = axis;
  nodes_[static_cast<std::size_t>(id)].split = split;
  nodes_[static_cast<std::size_t>(id)].left = left;
  nodes_[static_cast<std::size_t>(id)].right = right;
  return id;
}

void KdTree3::search(int node_id, const Eigen::Vector3d& query, std::size_t& best, double& best_d2) const {
  const Node& node = nodes_[static_cast<std::size_t>(node_id)];
  if (node.axis < 0) {
    for (std::size_t i = node.begin; i < node.end; ++i) {
      const double d2 = (points_[order_[i]] - query).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = order_[i];
      }
    }
    return;
  }
  // Left holds coordinates <= split (nth_element), right >= split.
  const double diff = query(node.axis) - node.split;
  const int first = diff <= 0 ? node.left : node.right;
  const int second = diff <= 0 ? node.right : node.left;
  search(first, query, best, best_d2);
  if (diff * diff < best_d2) search(second, query, best, best_d2);
}

bool KdTree3::nearest(const Eigen::Vector3d& query, std::size_t& index, double& squared_distance) const {
  if (points_.empty()) return false;
  index = 0;
  squared_distance = std::numeric_limits<double>::infinity();
  search(0, query, index, squared_distance);
  return true;
}

}  // namespace fslam::eval
