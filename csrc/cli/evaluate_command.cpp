// `fslam evaluate --dataset D --root DATA --results DIR`: per-sequence ATE tables (Markdown + CSV) as the paper's.
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "command.h"
#include "fslam/eval/dataset_evaluation.h"
#include "fslam/util/check.h"

namespace fslam::cli {
namespace {

struct EvaluateOptions {
  std::string dataset, root, results, output;
  std::string align = "sim3";
  std::string assoc = "evo";
  double max_diff = -1;
  bool body_frame = false;
  double auc_tau = 0.08;
  std::string auc = "droid";
};

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  FSLAM_CHECK(out.good(), "evaluate: cannot write ", path.string());
  out << text;
  out.flush();
  FSLAM_CHECK(out.good(), "evaluate: error writing ", path.string());
}

void run(const EvaluateOptions& o) {
  eval::DatasetEvalOptions options;
  options.dataset = o.dataset;
  options.root = o.root;
  options.results = o.results;
  options.trajectory.alignment = eval::parse_alignment(o.align);
  options.trajectory.association = eval::parse_association_rule(o.assoc);
  options.trajectory.max_diff = o.max_diff;
  options.euroc_cam0 = !o.body_frame;
  options.auc_tau = o.auc_tau;
  options.auc_definition = eval::parse_auc_definition(o.auc);
  const eval::DatasetEvaluation evaluation = eval::evaluate_dataset(options);
  const std::string markdown = eval::to_markdown(evaluation);
  std::cout << markdown;
  const std::filesystem::path output(o.output.empty() ? o.results : o.output);
  std::filesystem::create_directories(output);
  write_text(output / ("ate_" + o.dataset + ".md"), markdown);
  write_text(output / ("ate_" + o.dataset + ".csv"), eval::to_csv(evaluation));
  std::cout << "\nwrote " << (output / ("ate_" + o.dataset + ".md")).string() << " and .csv\n";
}

}  // namespace

void add_evaluate_command(CLI::App& app) {
  CLI::App* command =
      app.add_subcommand("evaluate", "ATE tables over a dataset's sequences (Markdown + CSV, the paper's protocol)");
  auto o = std::make_shared<EvaluateOptions>();
  command->add_option("--dataset", o->dataset, "tum, euroc, eth3d, 7scenes or tartanair")->required();
  command->add_option("--root", o->root, "dataset root holding the ground truth")->required();
  command->add_option("--results", o->results, "folder of estimated trajectories (<sequence>.txt, TUM)")->required();
  command->add_option("--output", o->output, "where ate_<dataset>.md/.csv go (default: --results)");
  command->add_option("--align", o->align, "none, se3, sim3 or scale")->capture_default_str();
  command->add_option("--assoc", o->assoc, "evo or tum")->capture_default_str();
  command->add_option("--max-diff", o->max_diff, "association window in seconds (default: the rule's)");
  command->add_flag("--body-frame", o->body_frame, "EuRoC: keep the body-frame ground truth (no T_BS to cam0)");
  command->add_option("--auc-tau", o->auc_tau, "ETH3D AUC threshold in metres")->capture_default_str();
  command->add_option("--auc", o->auc, "ETH3D AUC definition: droid (sum, cm) or normalized (mean, [0, 1])")
      ->capture_default_str();
  command->callback([o] { run(*o); });
}

}  // namespace fslam::cli
