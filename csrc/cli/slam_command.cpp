// `fslam slam --config configs/slam/X.yaml --input PATH|camera:N|URL [--dataset D] [--weights W]
// --flow-source network|classical|oracle --output DIR [--plot] [--view] [key=value ...]`: online SLAM over a sequence
// or a live stream (the run: fslam/slam/slam_run.h), progress on the terminal; Ctrl-C ends the input and the run
// finishes. Outputs are written atomically into DIR (fslam/slam/slam_outputs.h, plus config.yaml, with --plot
// trajectory.png and with --view viewer.html, fslam/eval/viewer_page.h). A run that outgrows its keyframe buffer
// writes everything so far and exits nonzero.
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>

#include "command.h"
#include "fslam/base/dataset_registry.h"
#include "fslam/base/run_folder.h"
#include "fslam/data/live_stream.h"
#include "fslam/data/readers.h"
#include "fslam/eval/viewer_page.h"
#include "fslam/slam/classical_flow_source.h"
#include "fslam/slam/flow_source_factory.h"
#include "fslam/slam/slam_config.h"
#include "fslam/slam/slam_run.h"
#include "fslam/util/check.h"
#include "stop_on_signal.h"

namespace fslam::cli {
namespace {

namespace fs = std::filesystem;

struct SlamCommandOptions {
  ConfigOptions config;
  std::string input, dataset, weights, flow_source = "network", output;
  bool plot = false;
  bool view = false;
};

// The --dataset values: the registry's datasets, then the two plain inputs.
std::string dataset_choices() {
  std::string names;
  for (const base::DatasetInfo& known : base::datasets()) names += known.name + ", ";
  return names + "folder or video";
}

std::unique_ptr<data::Sequence> open_input(const std::string& dataset, const fs::path& input,
                                           const data::ReaderOptions& reader, const fs::path& calibration) {
  if (dataset.empty()) return data::open_sequence(input, reader, calibration);
  if (dataset == "folder") return data::open_image_folder(input, calibration, reader);
  if (dataset == "video") return data::open_video(input, calibration, reader);
  for (const base::DatasetInfo& known : base::datasets())
    if (known.name == dataset) return data::open_dataset(known, input, reader);
  throw Error("--dataset must be " + dataset_choices() + ", got '" + dataset + "'");
}

// A dataset sequence, or a live stream (camera:N, a stream URL) when no --dataset is given.
slam::FrameInput open_frames(const SlamCommandOptions& o, const data::ReaderOptions& reader,
                             const fs::path& calibration) {
  if (o.dataset.empty() && data::is_live_source(o.input)) {
    FSLAM_CHECK(o.flow_source != "oracle", o.input,
                ": the oracle flow source needs ground truth; a live source has none");
    return slam::FrameInput(std::make_unique<data::LiveStream>(o.input, calibration, reader));
  }
  return slam::FrameInput(open_input(o.dataset, o.input, reader, calibration));
}

void run_slam_command(const SlamCommandOptions& o) {
  const io::Config config = resolve_config(slam_command_config(), o.config);
  const slam::SlamConfig settings = slam::slam_config_from(config);
  slam::SlamRunOptions run;
  run.slam = settings.slam;
  run.output = o.output;
  run.config_yaml = config.dump();
  run.plot = o.plot;
  data::ReaderOptions reader = settings.input;
  reader.load_depth = o.flow_source == "oracle";
  slam::FrameInput input = open_frames(o, reader, settings.calibration);
  std::shared_ptr<slam::FlowSource> source = slam::make_flow_source(o.flow_source, o.weights, config);
  if (o.flow_source == "network") spdlog::info("slam: network from {} on {}", o.weights, source->device().str());
  const int64_t n = input.size();
  spdlog::info("slam: {} ({}, {}x{}), flow source {}, output {}", input.name(),
               n >= 0 ? std::to_string(n) + " frames" : std::string("live: Ctrl-C ends the run"), input.width(),
               input.height(), source->name(), o.output);
  const StopOnSignal stop;  // Ctrl-C ends the input; the run then finishes and writes its outputs
  auto last_report = std::chrono::steady_clock::now();
  const slam::SlamRunSummary summary = slam::run_slam(
      run, input, source,
      [&](const slam::SlamProgress& p) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last_report < std::chrono::seconds(2) && p.frames != p.total) return;
        last_report = now;
        if (p.total >= 0) {
          spdlog::info("frame {}/{}  keyframes {}  {:.1f} FPS  ETA {:.0f} s", p.frames, p.total, p.keyframes, p.fps,
                       p.eta_seconds);
        } else {
          spdlog::info("frame {}  keyframes {}  {:.1f} FPS", p.frames, p.keyframes, p.fps);
        }
      },
      stop.flag());
  const base::RunStats& s = summary.stats;
  for (const std::string& reason : summary.skipped) spdlog::warn("slam: frame skipped: {}", reason);
  if (summary.interrupted) spdlog::warn("slam: stopped by a signal after {} frames; finished with those", s.frames);
  spdlog::info(
      "slam: {} frames, {} keyframes ({} removed), {:.2f} FPS (motion filter {:.1f}, frontend {:.1f}, "
      "backend {:.1f}, filler {:.1f} s), peak RSS {:.0f} MiB",
      s.frames, s.keyframes, s.removed_keyframes, s.fps(), s.times.motion_filter, s.times.frontend, s.times.backend,
      s.times.filler, s.peak_rss_bytes / 1048576.0);
  if (const auto* classical = dynamic_cast<const slam::ClassicalFlowSource*>(source.get())) {
    const slam::ClassicalFlowStats& c = classical->stats();
    spdlog::info(
        "slam: classical flow: {} pairs computed ({:.1f} s, DIS both ways and the checks), {} served by the "
        "pair cache, {} edge updates on stored targets; BA of the updates {:.1f} s",
        c.pairs_computed, c.pair_seconds, c.cache_hits, c.edge_reuses, c.ba_seconds);
  }
  if (summary.ate_rmse) {
    spdlog::info("slam: Sim(3) ATE rmse {:.9g} m over {} frames; plot {}", *summary.ate_rmse, summary.ate_frames,
                 base::RunFolder(o.output).trajectory_plot().string());
  } else if (o.plot) {
    spdlog::warn("slam: --plot needs ground-truth poses (the plot shows the aligned estimate against them); none");
  }
  spdlog::info("slam: wrote {} files into {}", summary.files.written.size(), o.output);
  if (o.view) {
    const fs::path page = base::RunFolder(o.output).viewer_page();
    const eval::ViewerPageInfo info = eval::write_viewer_page(page, eval::read_slam_results(o.output));
    spdlog::info("slam: viewer {} ({} of {} points)", page.string(), info.points_shown, info.points_total);
  }
  if (!summary.complete) throw Error(s.message);
}

}  // namespace

const CommandConfig& slam_command_config() {
  static const CommandConfig command{"slam", slam::slam_config_defaults(), slam::slam_renamed_keys(),
                                     [](const io::Config& config) { slam::slam_config_from(config); },
                                     slam::slam_config_table().describe()};
  return command;
}

void add_slam_command(CLI::App& app) {
  CLI::App* command =
      app.add_subcommand("slam", "online monocular SLAM on a sequence: trajectory, keyframe depths, stats");
  auto o = std::make_shared<SlamCommandOptions>();
  add_config_options(*command, o->config);
  command
      ->add_option("--input", o->input,
                   "a dataset folder, an image folder, a video file, or a live source: camera:N (device N) or a "
                   "stream URL (rtsp://, http://); Ctrl-C ends a run and writes its outputs")
      ->required();
  command->add_option("--dataset", o->dataset, dataset_choices() + " (default: detected from the layout)");
  command->add_option("--weights", o->weights, "network weights: a training checkpoint or an exported .fslam file");
  command
      ->add_option("--flow-source", o->flow_source,
                   "network, classical (OpenCV's DIS optical flow: no weights) or oracle (ground-truth induced flow, "
                   "for testing; needs poses and depth)")
      ->capture_default_str();
  command->add_option("--output", o->output, "output directory")->required();
  command->add_flag("--plot", o->plot, "also write trajectory.png (estimate aligned to the ground truth)");
  command->add_flag("--view", o->view, "also write viewer.html (fslam view: cloud, trajectory, keyframes in 3-D)");
  command->callback([o] { run_slam_command(*o); });
}

}  // namespace fslam::cli
