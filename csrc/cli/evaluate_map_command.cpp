// `fslam evaluate-map EST.ply GT.ply`: accuracy, completion and Chamfer distance of a dense map, after the Sim(3)
// of the trajectory pair (--traj-ref / --traj-est) and an optional ICP.
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>

#include "command.h"
#include "fslam/base/ply.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/eval/map_metrics.h"
#include "fslam/eval/trajectory_metrics.h"
#include "fslam/util/check.h"

namespace fslam::cli {
namespace {

struct EvaluateMapOptions {
  std::string est_cloud, gt_cloud, traj_ref, traj_est;
  std::string align = "sim3";
  double max_distance = 0.5;
  int icp = 0;
  double icp_max_pair_distance = 0.1;
  bool json = false;
};

void run(const EvaluateMapOptions& o) {
  FSLAM_CHECK(o.traj_ref.empty() == o.traj_est.empty(),
              "evaluate-map: give both --traj-ref and --traj-est (or neither: the clouds are compared as they are)");
  eval::Similarity3 est_to_gt;
  if (!o.traj_ref.empty()) {
    eval::TrajectoryEvalOptions options;
    options.alignment = eval::parse_alignment(o.align);
    est_to_gt =
        eval::compute_ate(base::read_trajectory(o.traj_ref), base::read_trajectory(o.traj_est), options).transform;
  }
  eval::MapMetricsOptions options;
  options.max_distance = o.max_distance;
  options.icp_iterations = o.icp;
  options.icp_max_pair_distance = o.icp_max_pair_distance;
  const eval::MapMetrics m = eval::compute_map_metrics(base::read_ply(o.est_cloud).points,
                                                       base::read_ply(o.gt_cloud).points, est_to_gt, options);
  const std::pair<const char*, double> values[] = {
      {"accuracy", m.accuracy},           {"completion", m.completion},           {"chamfer", m.chamfer},
      {"accuracy_rmse", m.accuracy_rmse}, {"completion_rmse", m.completion_rmse}, {"chamfer_rmse", m.chamfer_rmse},
      {"scale", m.transform.scale}};
  std::cout << std::setprecision(12);
  if (o.json) {
    std::cout << "{\"max_distance\": " << o.max_distance;
    for (const auto& [name, value] : values) std::cout << ", \"" << name << "\": " << value;
    std::cout << "}\n";
  } else {
    std::cout << "map metrics (m), distances clipped at " << o.max_distance << "\n";
    for (const auto& [name, value] : values) std::cout << name << " " << value << "\n";
  }
}

}  // namespace

void add_evaluate_map_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand(
      "evaluate-map", "dense map accuracy / completion / Chamfer (metres) against a ground-truth point cloud");
  auto o = std::make_shared<EvaluateMapOptions>();
  command->add_option("EST", o->est_cloud, "estimated point cloud (PLY)")->required();
  command->add_option("GT", o->gt_cloud, "ground-truth point cloud (PLY)")->required();
  command->add_option("--traj-ref", o->traj_ref, "reference trajectory: the alignment is fitted on this pair");
  command->add_option("--traj-est", o->traj_est, "estimated trajectory (the frame of EST)");
  command->add_option("--align", o->align, "alignment fitted on the trajectories: se3, sim3, scale or none")
      ->capture_default_str();
  command->add_option("--max-distance", o->max_distance, "clip distances here (metres)")->capture_default_str();
  command->add_option("--icp", o->icp, "point-to-point ICP iterations after the alignment (0: none)")
      ->capture_default_str();
  command->add_option("--icp-max-pair-distance", o->icp_max_pair_distance, "ICP pairs farther apart are ignored")
      ->capture_default_str();
  command->add_flag("--json", o->json, "print the result as one JSON object");
  command->callback([o] { run(*o); });
}

}  // namespace fslam::cli
