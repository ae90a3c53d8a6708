// `fslam synth --output DIR --scenes N --frames F --seed S [--textures DIR] [--layout tartanair|tum|euroc]`: synthetic
// scenes with exact ground truth in TartanAir's layout (fslam/data/synth.h) or a benchmark's
// (fslam/data/synth_layouts.h); `--bench-loader N` then times the training clip loader on them.
#include <ATen/Parallel.h>

#include <chrono>
#include <iostream>
#include <memory>
#include <string>

#include "command.h"
#include "fslam/data/clip_loader.h"
#include "fslam/data/synth.h"
#include "fslam/data/synth_layouts.h"
#include "fslam/util/check.h"

namespace fslam::cli {
namespace {

struct SynthCommandOptions {
  std::string output, textures, layout = "tartanair";
  int64_t scenes = 1, frames = 100, width = 640, height = 480;
  uint64_t seed = 0;
  double step = 0.04, exposure = 0.1;
  int64_t bench_clips = 0, workers = 2;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void generate(const SynthCommandOptions& o) {
  data::SynthOptions synth;
  synth.frames = o.frames;
  synth.seed = o.seed;
  synth.texture_dir = o.textures;
  synth.width = o.width;
  synth.height = o.height;
  const double f = o.width / 2.0;
  synth.intrinsics = {f, f, o.width / 2.0, o.height / 2.0};
  synth.step = o.step;
  synth.exposure_variation = o.exposure;
  const auto start = std::chrono::steady_clock::now();
  const auto dirs = data::write_synth_sequences(o.output, synth, o.scenes, data::synth_layout_from_name(o.layout));
  const double seconds = seconds_since(start);
  for (const auto& dir : dirs) std::cout << dir.string() << "\n";
  const double total = static_cast<double>(o.scenes * o.frames);
  std::cout << "wrote " << o.scenes << " scenes x " << o.frames << " frames (" << synth.width << "x" << synth.height
            << ") in " << seconds << " s: " << total / seconds << " frames/s, " << at::get_num_threads()
            << " intra-op threads\n";
}

void bench_loader(const SynthCommandOptions& o) {
  auto start = std::chrono::steady_clock::now();
  auto dataset = std::make_shared<const data::TartanAirDataset>(o.output, data::Split::kAll);
  std::cout << "dataset: " << dataset->sequences().size() << " sequences, frame graphs ready in "
            << seconds_since(start) << " s\n";
  data::LoaderOptions loader_options;
  loader_options.workers = o.workers;
  loader_options.seed = o.seed;
  data::ClipLoader loader(dataset, data::ClipOptions{}, loader_options);
  loader.next();  // the first clip includes the workers' start-up
  start = std::chrono::steady_clock::now();
  for (int64_t k = 0; k < o.bench_clips; ++k) loader.next();
  const double seconds = seconds_since(start);
  std::cout << "loader: " << o.bench_clips << " clips (6x3x384x512, augmented) in " << seconds
            << " s = " << o.bench_clips / seconds << " clips/s with " << o.workers
            << " workers; rejected (repeated frames) " << loader.stats().rejected_repeated.load()
            << ", skipped (no neighbour in flow range) " << loader.stats().skipped_no_neighbour.load() << "\n";
}

}  // namespace

void add_synth_command(CLI::App& app) {
  auto options = std::make_shared<SynthCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "synth",
      "render synthetic textured rooms along smooth camera paths into TartanAir's layout, or a benchmark's "
      "(exact depth, poses)");
  command
      ->add_option("--output", options->output,
                   "output directory (scenes go to DIR/synth_NNN/Easy/P000, or DIR/<the benchmark's sequence folder>)")
      ->required();
  command
      ->add_option("--layout", options->layout,
                   "tartanair | tum (rgb/, depth/ x5000, groundtruth.txt, calibration.txt) | euroc (mav0/cam0 gray, "
                   "sensor.yaml with EuRoC's cam0 T_BS, body ground truth)")
      ->capture_default_str();
  command->add_option("--scenes", options->scenes, "number of scenes (0: generate nothing)")->capture_default_str();
  command->add_option("--frames", options->frames, "frames per scene")->capture_default_str();
  command->add_option("--seed", options->seed, "random seed (scene k depends on seed and k only)")
      ->capture_default_str();
  command->add_option("--textures", options->textures, "folder of images used as surface textures (optional)");
  command->add_option("--width", options->width, "image width (fx = fy = width/2, cx = width/2)")
      ->capture_default_str();
  command->add_option("--height", options->height, "image height (cy = height/2)")->capture_default_str();
  command->add_option("--step", options->step, "mean camera travel per frame in metres")->capture_default_str();
  command->add_option("--exposure-variation", options->exposure, "relative per-frame exposure change")
      ->capture_default_str();
  command
      ->add_option("--bench-loader", options->bench_clips,
                   "then time the training clip loader on DIR over this many 6-frame 384x512 clips")
      ->capture_default_str();
  command->add_option("--workers", options->workers, "loader worker threads for --bench-loader")->capture_default_str();
  command->callback([options] {
    FSLAM_CHECK(options->scenes >= 0, "synth: --scenes must be >= 0, got ", options->scenes);
    if (options->scenes > 0) generate(*options);
    if (options->bench_clips > 0) bench_loader(*options);
  });
}

}  // namespace fslam::cli
