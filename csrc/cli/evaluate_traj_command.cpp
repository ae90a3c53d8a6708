// `fslam evaluate-traj REF EST`: ATE (and optionally RPE) of one trajectory pair, printed like evo_ape.
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>

#include "command.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/eval/trajectory_metrics.h"
#include "fslam/eval/trajectory_plot.h"
#include "fslam/util/check.h"

namespace fslam::cli {
namespace {

struct EvaluateTrajOptions {
  std::string ref, est;
  std::string align = "sim3";
  std::string assoc = "evo";
  std::string format = "auto", ref_format, est_format;
  bool strict = false;
  double max_diff = -1;
  double offset = 0;
  int n_align = -1;
  bool json = false;
  std::string plot;
  double rpe_delta = 0;
  std::string rpe_unit = "f";
};

void run(const EvaluateTrajOptions& o) {
  FSLAM_CHECK(!(o.json && o.rpe_delta > 0),
              "evaluate-traj: --rpe-delta prints text; it cannot be combined with --json");
  base::TrajectoryReadOptions read;
  read.strict_tum = o.strict;
  read.format = base::parse_trajectory_format(o.ref_format.empty() ? o.format : o.ref_format);
  const base::Trajectory ref = base::read_trajectory(o.ref, read);
  read.format = base::parse_trajectory_format(o.est_format.empty() ? o.format : o.est_format);
  const base::Trajectory est = base::read_trajectory(o.est, read);
  eval::TrajectoryEvalOptions options;
  options.alignment = eval::parse_alignment(o.align);
  options.association = eval::parse_association_rule(o.assoc);
  options.max_diff = o.max_diff;
  options.est_offset = o.offset;
  options.n_align = o.n_align;
  const eval::AteResult result = eval::compute_ate(ref, est, options);
  std::cout << (o.json ? eval::format_ate_json(result) : eval::format_ate_report(result));
  if (o.rpe_delta > 0) {
    eval::RpeOptions rpe_options;
    rpe_options.delta = o.rpe_delta;
    rpe_options.unit = eval::parse_delta_unit(o.rpe_unit);
    const eval::RpeResult rpe = eval::compute_rpe(result.ref, result.est, rpe_options);
    std::cout << "RPE delta " << o.rpe_delta << " " << o.rpe_unit << ", " << rpe.pairs.size() << " pairs\n";
    for (const auto& [name, value] : rpe.translation.named())
      std::cout << "rpe_trans_" << name << " " << std::setprecision(12) << value << "\n";
    for (const auto& [name, value] : rpe.rotation_deg.named())
      std::cout << "rpe_rot_deg_" << name << " " << std::setprecision(12) << value << "\n";
  }
  if (!o.plot.empty()) eval::write_trajectory_plot(result, o.plot);
}

}  // namespace

void add_evaluate_traj_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand(
      "evaluate-traj", "absolute trajectory error (ATE, translation, metres) of an estimate against a reference");
  auto o = std::make_shared<EvaluateTrajOptions>();
  command->add_option("REF", o->ref, "reference trajectory (TUM, EuRoC csv or KITTI)")->required();
  command->add_option("EST", o->est, "estimated trajectory")->required();
  command->add_option("--align", o->align, "none, se3, sim3 (monocular) or scale")->capture_default_str();
  command
      ->add_option("--assoc", o->assoc, "evo (nearest stamp, many-to-one, <= max-diff) or tum (one-to-one, < max-diff)")
      ->capture_default_str();
  command->add_option("--max-diff", o->max_diff, "association window in seconds (default: 0.01 evo, 0.02 tum)");
  command->add_option("--offset", o->offset, "seconds added to the estimate's stamps")->capture_default_str();
  command->add_option("--n-align", o->n_align, "align on the first N pairs only (default: all)");
  command->add_option("--format", o->format, "auto, tum, euroc or kitti (both files)")->capture_default_str();
  command->add_option("--ref-format", o->ref_format, "format of REF (overrides --format)");
  command->add_option("--est-format", o->est_format, "format of EST (overrides --format)");
  command->add_flag("--strict", o->strict, "parse TUM files strictly as evo does (single spaces, 8 fields)");
  command->add_flag("--json", o->json, "print the result as one JSON object");
  command->add_option("--plot", o->plot, "write a PNG of both trajectories (top view, aligned, coloured by error)");
  command->add_option("--rpe-delta", o->rpe_delta, "also print the RPE for this delta (0: no RPE)");
  command->add_option("--rpe-unit", o->rpe_unit, "RPE delta unit: f (frames), m (metres) or d (degrees)")
      ->capture_default_str();
  command->callback([o] { run(*o); });
}

}  // namespace fslam::cli
