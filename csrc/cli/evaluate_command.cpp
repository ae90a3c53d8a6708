// `fslam evaluate --dataset D --root DATA --results DIR`: per-sequence ATE (+ map, FPS) tables, Markdown + CSV, as
// the paper's.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "fslam/base/atomic_file.h"
#include "fslam/base/dataset_registry.h"
#include "fslam/eval/dataset_evaluation.h"
#include "fslam/util/check.h"

namespace fslam::cli {
namespace {

struct EvaluateOptions {
  std::string dataset, root, results, output;
  std::vector<std::string> sequences;
  std::string align = "sim3";
  std::string assoc = "evo";
  double max_diff = -1;
  bool keyframes = false;
  double frame_rate = 30.0;
  std::string gt_frame = "body";
  bool map = false;
  std::string reference_cloud;
  double max_distance = 0.5;
  int icp = 0;
  double icp_max_pair_distance = 0.1;
  eval::DepthFusionOptions fusion;
  double auc_tau = 0.08;
  std::string auc = "eth3d";
};

void run(const EvaluateOptions& o) {
  eval::DatasetEvalOptions options;
  options.dataset = o.dataset;
  options.root = o.root;
  options.results = o.results;
  options.sequences = o.sequences;
  options.trajectory.alignment = eval::parse_alignment(o.align);
  options.trajectory.association = eval::parse_association_rule(o.assoc);
  options.trajectory.max_diff = o.max_diff;
  options.keyframes = o.keyframes;
  options.frame_rate = o.frame_rate;
  FSLAM_CHECK(o.gt_frame == "body" || o.gt_frame == "cam0", "evaluate: --gt-frame must be body or cam0, got '",
              o.gt_frame, "'");
  options.euroc_cam0 = o.gt_frame == "cam0";
  options.map = o.map;
  options.reference_cloud = o.reference_cloud;
  options.map_metrics.max_distance = o.max_distance;
  options.map_metrics.icp_iterations = o.icp;
  options.map_metrics.icp_max_pair_distance = o.icp_max_pair_distance;
  options.fusion = o.fusion;
  options.auc_tau = o.auc_tau;
  options.auc_definition = eval::parse_auc_definition(o.auc);
  const eval::DatasetEvaluation evaluation = eval::evaluate_dataset(options);
  const std::string markdown = eval::to_markdown(evaluation);
  std::cout << markdown;
  const std::filesystem::path output(o.output.empty() ? o.results : o.output);
  std::filesystem::create_directories(output);
  const std::string stem = "ate_" + o.dataset + (o.keyframes ? "_keyframes" : "");
  base::write_file_atomic(output / (stem + ".md"), markdown);
  base::write_file_atomic(output / (stem + ".csv"), eval::to_csv(evaluation));
  std::cout << "\nwrote " << (output / (stem + ".md")).string() << " and .csv\n";
}

}  // namespace

void add_evaluate_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand(
      "evaluate", "ATE, map and FPS tables over a dataset's sequences (Markdown + CSV, the paper's protocol)");
  auto o = std::make_shared<EvaluateOptions>();
  command->add_option("--dataset", o->dataset, base::dataset_names())->required();
  command->add_option("--root", o->root, "dataset root holding the ground truth")->required();
  command
      ->add_option("--results", o->results,
                   "results folder: <sequence>/trajectory.txt, keyframes.txt, cloud.ply, stats.json")
      ->required();
  command->add_option("--output", o->output, "where ate_<dataset>.md/.csv go (default: --results)");
  command
      ->add_option("--sequences", o->sequences,
                   "comma-separated sub-directories of --root to evaluate (default: the dataset's list)")
      ->delimiter(',');
  command->add_option("--align", o->align, "none, se3, sim3 or scale")->capture_default_str();
  command->add_option("--assoc", o->assoc, "evo or tum")->capture_default_str();
  command->add_option("--max-diff", o->max_diff, "association window in seconds (default: the rule's)");
  command->add_flag("--keyframes", o->keyframes, "evaluate <sequence>/keyframes.txt instead of trajectory.txt");
  command
      ->add_option("--frame-rate", o->frame_rate,
                   "7-Scenes / TartanAir ground-truth stamps are frame index / this (the SLAM run's fps)")
      ->capture_default_str();
  command
      ->add_option("--gt-frame", o->gt_frame,
                   "EuRoC ground truth: body (as DROID-SLAM's test_euroc.py and evo: comparable numbers) or cam0 "
                   "(T_WB*T_BS with mav0/cam0/sensor.yaml: the exact camera trajectory)")
      ->capture_default_str();
  command->add_flag("--map", o->map, "map metrics for every sequence (automatic when the results hold cloud.ply)");
  command->add_option("--reference-cloud", o->reference_cloud,
                      "reference cloud (PLY) relative to each sequence folder (default: the dataset's, see docs)");
  command->add_option("--max-distance", o->max_distance, "map metrics: clip distances here (metres)")
      ->capture_default_str();
  command->add_option("--icp", o->icp, "map metrics: point-to-point ICP iterations after the alignment")
      ->capture_default_str();
  command->add_option("--icp-max-pair-distance", o->icp_max_pair_distance, "ICP pairs farther apart are ignored")
      ->capture_default_str();
  command->add_option("--fuse-frame-stride", o->fusion.frame_stride, "7-Scenes reference: every n-th depth map")
      ->capture_default_str();
  command->add_option("--fuse-pixel-stride", o->fusion.pixel_stride, "7-Scenes reference: every n-th pixel")
      ->capture_default_str();
  command->add_option("--fuse-voxel", o->fusion.voxel_size, "7-Scenes reference: voxel size (metres, 0: none)")
      ->capture_default_str();
  command->add_option("--auc-tau", o->auc_tau, "ETH3D AUC: maximum ATE of the curve (metres)")->capture_default_str();
  command->add_option("--auc", o->auc, "ETH3D AUC: eth3d (area in cm x sequences, the paper's) or normalized")
      ->capture_default_str();
  command->callback([o] { run(*o); });
}

}  // namespace fslam::cli
