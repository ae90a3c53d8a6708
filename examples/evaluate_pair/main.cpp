// evaluate_pair REFERENCE ESTIMATE [none|se3|sim3|scale]: the ATE of an estimated trajectory against a reference,
// through the fslam::eval library (files in any format `fslam evaluate-traj` reads; pairs by time stamp as evo).
#include <exception>
#include <iostream>
#include <string>

#include "fslam/base/trajectory_io.h"
#include "fslam/eval/trajectory_metrics.h"
#include "fslam/eval/umeyama.h"

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::cerr << "usage: evaluate_pair REFERENCE ESTIMATE [none|se3|sim3|scale]\n";
    return 2;
  }
  try {
    const fslam::base::Trajectory ref = fslam::base::read_trajectory(argv[1]);
    const fslam::base::Trajectory est = fslam::base::read_trajectory(argv[2]);
    fslam::eval::TrajectoryEvalOptions options;
    options.alignment = fslam::eval::parse_alignment(argc == 4 ? argv[3] : "sim3");
    const fslam::eval::AteResult ate = fslam::eval::compute_ate(ref, est, options);
    std::cout.precision(10);
    std::cout << "pairs " << ate.pairs.size() << "\nrmse " << ate.stats.rmse << "\n";
  } catch (const std::exception& error) {
    std::cerr << error.what() << "\n";
    return 1;
  }
  return 0;
}
