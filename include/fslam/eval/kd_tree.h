// A static 3-D k-d tree for nearest-neighbour queries on point clouds (float64), built once in O(n log n).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace fslam::eval {

class KdTree3 {
 public:
  // Copies the points; an empty cloud is allowed (every query then reports no neighbour).
  explicit KdTree3(std::vector<Eigen::Vector3d> points);

  std::size_t size() const { return points_.size(); }

  // Index of the nearest point to `query` and its squared distance; returns false on an empty tree.
  bool nearest(const Eigen::Vector3d& query, std::size_t& index, double& squared_distance) const;

 private:
  struct Node {
    std::size_t begin, end;  // range in order_; leaves when end − begin <= kLeafSize
    int axis;                // split axis, −1 for a leaf
    double split;
    int left, right;  // child nodes, −1 for a leaf
  };
  static constexpr std::size_t kLeafSize = 8;

  int build(std::size_t begin, std::size_t end);
  void search(int node, const Eigen::Vector3d& query, std::size_t& best, double& best_d2) const;

  std::vector<Eigen::Vector3d> points_;
  std::vector<std::size_t> order_;
  std::vector<Node> nodes_;
};

}  // namespace fslam::eval
