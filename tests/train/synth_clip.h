// One training clip rendered by the synthetic renderer (data/synth.h) with exact depth and poses, normalised as the
// clip loader does (data::clip_scale), for the tests that train on a fixed clip.
#pragma once

#include <ATen/ATen.h>

#include <cstdint>
#include <vector>

#include "fslam/base/dataset_registry.h"
#include "fslam/data/synth.h"
#include "fslam/data/tartanair_dataset.h"
#include "fslam/train/trainer.h"

namespace fslam::train::trainer_testing {

struct SynthClipOptions {
  int64_t width = 128, height = 96;
  int64_t frames = 6;        // clip frames
  int64_t frame_stride = 2;  // scene frames between clip frames
  int64_t scene = 0;
  uint64_t seed = 11;
  double step = 0.06;  // camera travel per scene frame, metres
  int64_t band = 2;    // edges 1 ≤ |i − j| ≤ band, both directions
};

inline TrainBatch synth_clip(const SynthClipOptions& options) {
  data::SynthOptions synth;
  synth.width = options.width;
  synth.height = options.height;
  synth.intrinsics = base::tartanair_intrinsics(options.width, options.height);
  synth.frames = options.frames * options.frame_stride;
  synth.seed = options.seed;
  synth.step = options.step;
  const data::SynthScene scene(synth, options.scene);
  std::vector<at::Tensor> images, disps, poses;
  for (int64_t k = 0; k < options.frames; ++k) {
    const int64_t frame = k * options.frame_stride;
    const data::SynthView view = scene.render(frame);
    images.push_back(view.image);
    disps.push_back(1.0 / view.depth);
    const std::array<double, 7> pose = scene.cam_from_world(frame).to_array();
    poses.push_back(at::tensor(std::vector<double>(pose.begin(), pose.end()), at::kDouble));
  }
  at::Tensor disp = at::stack(disps).to(at::kFloat);
  at::Tensor pose = at::stack(poses);
  const double scale = data::clip_scale(disp, false);
  disp = disp / scale;
  pose.slice(1, 0, 3).mul_(scale);
  TrainBatch batch;
  batch.images = at::stack(images).unsqueeze(0);
  batch.disps = disp.unsqueeze(0);
  batch.poses = pose.to(at::kFloat).unsqueeze(0);
  const std::array<double, 4> k = synth.intrinsics;
  batch.intrinsics = at::tensor({k[0], k[1], k[2], k[3]}, at::kFloat).view({1, 1, 4}).expand({1, options.frames, 4});
  std::vector<int64_t> ii, jj;
  for (int64_t i = 0; i < options.frames; ++i) {
    for (int64_t j = 0; j < options.frames; ++j) {
      if (i != j && std::abs(i - j) <= options.band) {
        ii.push_back(i);
        jj.push_back(j);
      }
    }
  }
  batch.ii = at::tensor(ii, at::kLong);
  batch.jj = at::tensor(jj, at::kLong);
  return batch;
}

}  // namespace fslam::train::trainer_testing
