// Synthetic scenes with exact ground truth, written in TartanAir's on-disk layout (`fslam synth`).
//
// A scene is a room (the inside of an axis-aligned box) with axis-aligned boxes standing on the floor or hanging in
// the air, every face textured (procedural value-noise/stripe/checker patterns, or tiles of the images given with
// `texture_dir`) and lit by ambient light plus a point light (Lambertian, so shading does not depend on the view;
// each frame also gets a small exposure change). The camera moves along a smooth random path (sums of low-frequency
// sinusoids for the centre and the look-at point) in the free middle of the room. Image and depth come from the
// same ray cast: for pixel (u, v) the ray ((u − cx)/fx, (v − cy)/fy, 1) in the camera, so the hit's parameter is its
// z-depth exactly.
//
// World frame: x right, y down (gravity), z forward — the camera's optical axes at rest. pose_left.txt stores
// camera→world in TartanAir's NED axes (x forward, y right, z down): (t, q) in NED = (t_z, t_x, t_y, q_z, q_x, q_y,
// q_w) of the optical-axes pose, which the reader's reorder [1, 2, 0, 4, 5, 3, 6] undoes.
#pragma once

#include <ATen/core/Tensor.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "fslam/base/dataset_registry.h"
#include "fslam/base/rigid3.h"

namespace fslam::data {

struct SynthOptions {
  int64_t width = 640, height = 480;
  std::array<double, 4> intrinsics = base::tartanair_intrinsics(640, 480);  // fx fy cx cy
  int64_t frames = 100;                                                     // frames per scene (≥ 1)
  uint64_t seed = 0;                  // scene and path come from (seed, scene index) alone
  std::filesystem::path texture_dir;  // optional: images to use as surface textures ("" = procedural only)
  double step = 0.04;                 // mean camera-centre travel per frame, metres
  double exposure_variation = 0.1;    // relative per-frame exposure change amplitude (0 = constant)
  void check() const;                 // throws fslam::Error naming the bad field
};

// One rendered view.
struct SynthView {
  at::Tensor image;  // [3, H, W] uint8 RGB
  at::Tensor depth;  // [H, W] float32 z-depth in metres (every pixel hits a surface: the room is closed)
};

class SynthScene {
 public:
  // Builds scene number `scene_index` of a dataset with options.seed.
  SynthScene(const SynthOptions& options, int64_t scene_index);
  ~SynthScene();
  SynthScene(SynthScene&&) noexcept;

  // The pose of frame k ∈ [0, options.frames) on the scene's camera path.
  base::Rigid3d cam_from_world(int64_t frame) const;
  // Renders frame k (parallel over image rows on std::threads).
  SynthView render(int64_t frame) const;
  // Renders from an arbitrary pose with exposure gain `exposure` (1 = none).
  SynthView render_pose(const base::Rigid3d& cam_from_world, double exposure) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The reference cloud of the map metrics (`fslam evaluate --map`): the exact depth of every 10th frame of a scene,
// every 4th pixel, back-projected into the ground truth's world frame. Frames are given in order with `add`.
class SynthReferenceCloud {
 public:
  void add(int64_t frame, const SynthView& view, const base::Rigid3d& cam_from_world,
           const std::array<double, 4>& intrinsics);
  void write(const std::filesystem::path& ply) const;  // float32 x y z, atomically

 private:
  std::vector<float> points_;  // x y z per point
};

// Writes scene `scene_index` to `dir` in TartanAir's layout: image_left/NNNNNN_left.png,
// depth_left/NNNNNN_left_depth.npy (float32 [H, W]), pose_left.txt (camera→world, NED, one line per frame), and
// gt_cloud.ply: the reference cloud of `fslam evaluate --map` (the exact depth of every 10th frame, every 4th pixel,
// in the ground truth's world frame).
// Returns the camera poses it wrote (cam_from_world, optical axes).
std::vector<base::Rigid3d> write_synth_scene(const std::filesystem::path& dir, const SynthOptions& options,
                                             int64_t scene_index);

// Writes `scenes` scenes to output/scene_NNN/ (each as write_synth_scene) and returns the scene directories.
std::vector<std::filesystem::path> write_synth_dataset(const std::filesystem::path& output, const SynthOptions& options,
                                                       int64_t scenes);

}  // namespace fslam::data
