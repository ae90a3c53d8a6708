// `fslam synth --output DIR --scenes N --frames F --seed S [--textures DIR]`: synthetic scenes with exact ground
// truth in TartanAir's layout (fslam/data/synth.h).
#include <ATen/Parallel.h>

#include <chrono>
#include <iostream>
#include <string>

#include "command.h"
#include "fslam/data/synth.h"
#include "fslam/util/check.h"

namespace fslam::cli {

void add_synth_command(CLI::App& app) {
  struct Options {
    std::string output, textures;
    int64_t scenes = 1, frames = 100, width = 640, height = 480;
    uint64_t seed = 0;
    double step = 0.04, exposure = 0.1;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "synth", "render synthetic textured rooms along smooth camera paths into TartanAir's layout (exact depth, poses)");
  command->add_option("--output", options->output, "output directory (scenes go to DIR/synth_NNN/Easy/P000)")
      ->required();
  command->add_option("--scenes", options->scenes, "number of scenes")->capture_default_str();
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
  command->callback([options] {
    data::SynthOptions synth;
    synth.frames = options->frames;
    synth.seed = options->seed;
    synth.texture_dir = options->textures;
    synth.width = options->width;
    synth.height = options->height;
    const double f = options->width / 2.0;
    synth.intrinsics = {f, f, options->width / 2.0, options->height / 2.0};
    synth.step = options->step;
    synth.exposure_variation = options->exposure;
    const auto start = std::chrono::steady_clock::now();
    const auto dirs = data::write_synth_dataset(options->output, synth, options->scenes);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (const auto& dir : dirs) std::cout << dir.string() << "\n";
    const double total = static_cast<double>(options->scenes * options->frames);
    std::cout << "wrote " << options->scenes << " scenes x " << options->frames << " frames (" << synth.width << "x"
              << synth.height << ") in " << seconds << " s: " << total / seconds << " frames/s with "
              << at::get_num_threads() << " threads\n";
  });
}

}  // namespace fslam::cli
