// TartanAir as a training set: sequence discovery, the per-sequence frame graph (cached on disk), and the clip
// sampler with augmentation (DESIGN.md §4 data/, §7 "Data").
//
// Layout: any directory under the root holding image_left/ and pose_left.txt is a sequence (real TartanAir:
// <scene>/<Easy|Hard>/<Pxxx>/; `fslam synth`: synth_NNN/Easy/P000/). Depth and translation are divided by
// `depth_scale` (5, as DROID-SLAM). Poses are world→camera after the NED reorder + inversion of the sequence reader.
//
// Frame graph (DROID-SLAM's data_readers/rgbd_utils.py compute_distance_matrix_flow): for every pair i ≠ j of the
// sequence, the mean magnitude (full-resolution pixels, each clamped at 100 grid pixels) of the flow induced in i's
// pixels by i's depth towards j and in j's pixels towards i, over the pixels that stay in front (z_j/z_i > 0.2),
// computed on the depth subsampled every `graph_subsample` pixels, invalid depth (none, < 0.01) filled with the
// frame's mean; symmetric; pairs where fewer than min_valid_fraction of both directions' pixels are in front are
// left out. Cached next to the data as
// frame_graph_<hash>.npy ([K, 3] float64 rows i, j, flow) + frame_graph_<hash>.key, where the key text holds a
// format version, the graph parameters and a hash of pose_left.txt and of the depth files' names and sizes, and
// <hash> is the key's hash: another key (other parameters, edited data) finds no cache and rebuilds; processes with
// different parameters never overwrite each other's files (writes are atomic).
//
// Clip: a random frame, then 5 times a next frame whose flow from the current one lies in [min_flow, max_flow]
// (preferring frames later in time), as DROID-SLAM. A clip with a repeated frame is rejected and counted; a start
// frame without any neighbour in range is skipped and counted. With `still_probability` (a departure from DROID-SLAM,
// docs/training.md) a clip holds the camera still for one step: a chain of N − 1 frames with one of its frames
// but the first shown twice in a row (the first two poses fix the training BA's gauge and scale: they need a
// baseline), so one pair of consecutive frames (and its two band edges) has zero motion.
#pragma once

#include <ATen/core/Tensor.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "fslam/base/rigid3.h"

namespace fslam::data {

struct TartanAirOptions {
  double depth_scale = 5.0;         // depth and translations divided by this
  int64_t graph_subsample = 16;     // pixel stride of the depth used for the frame graph (DROID-SLAM's f = 16)
  double min_valid_fraction = 0.7;  // pairs with fewer in-front subsampled pixels (both directions) are left out
  // Held-out sequences: relative paths under the root ("scene/Easy/P001") or their prefixes. Also read from
  // <root>/validation.txt (one per line) when that file exists.
  std::vector<std::string> validation;
  bool rebuild_graph = false;  // ignore the cache
  void check() const;
};

struct TartanAirSequence {
  std::string name;  // path relative to the root
  std::filesystem::path dir;
  std::vector<std::filesystem::path> images, depths;
  std::vector<base::Rigid3d> cam_from_world;  // translations scaled by 1/depth_scale
  std::array<double, 4> intrinsics{};         // native resolution
  int64_t width = 0, height = 0;
  // graph[i] = (j, mean flow in px) for every pair kept.
  std::vector<std::vector<std::pair<int32_t, float>>> graph;
  bool graph_from_cache = false;
};

enum class Split { kTrain, kValidation, kAll };

class TartanAirDataset {
 public:
  // Discovers and loads every sequence under `root` of the split (poses + file lists + frame graph). Throws
  // fslam::Error when no sequence is found, a pose file is malformed, or files are missing.
  TartanAirDataset(const std::filesystem::path& root, Split split, const TartanAirOptions& options = {});
  const std::vector<TartanAirSequence>& sequences() const { return sequences_; }
  const TartanAirOptions& options() const { return options_; }

 private:
  std::vector<TartanAirSequence> sequences_;
  TartanAirOptions options_;
};

// Mean induced flow of every pair (exposed for tests): [K, 3] float64 rows (i, j, flow) as stored in the cache.
at::Tensor compute_frame_graph(const TartanAirSequence& sequence, const TartanAirOptions& options);

struct ClipOptions {
  int64_t frames = 6;
  double min_flow = 8, max_flow = 96;       // px between consecutive clip frames
  int64_t height = 384, width = 512;        // crop size (multiples of 8)
  double min_scale = 0.8, max_scale = 1.2;  // random resize of the native image before the centre crop
  bool augment = true;  // colour jitter, grayscale and random scale (false: scale = cover, no jitter)
  double brightness = 0.25, contrast = 0.25, saturation = 0.25, hue = 0.4 / 3.14159;  // jitter ranges
  double grayscale_probability = 0.1;
  bool normalize_by_quantile = false;  // clip_scale's DROID-SLAM rule (default) or DPVO's quantile rule
  int64_t max_attempts = 100;          // sampling attempts per clip before it is an error
  // Probability that a clip shows one frame twice in a row (a still camera for one step): the network's first update
  // at the identity then also sees pairs whose right answer is no motion, as the SLAM motion filter's often are.
  double still_probability = 0;
  void check() const;
};

// The factor a clip's inverse depths are divided by (and its translations multiplied by). DROID-SLAM
// (data_readers/base.py, __getitem__): the mean of the inverse depths above 0.01, 1 when there are none. With
// `by_quantile`, DPVO's (dpvo/data_readers/base.py): 0.7 · the 0.98 quantile of all of them.
double clip_scale(const at::Tensor& disps, bool by_quantile);

// One training clip (N = ClipOptions::frames, H×W the crop).
struct Clip {
  at::Tensor images;      // [N, 3, H, W] uint8 RGB
  at::Tensor poses;       // [N, 7] float32 world→camera, translations in the normalised scale
  at::Tensor disps;       // [N, H, W] float32 inverse depth, normalised; 0 where invalid (no depth, NaN, Inf)
  at::Tensor intrinsics;  // [N, 4] float32 fx fy cx cy of the crop
  at::Tensor ii, jj;      // [E] int64 edges with 1 ≤ |i − j| ≤ 2 (18 for 6 frames)
  std::string sequence;
  std::vector<int64_t> frame_ids;
  double scale = 1;  // normalisation: disps were divided by it and translations multiplied by it
};

struct SamplerStats {
  std::atomic<int64_t> clips{0};
  std::atomic<int64_t> rejected_repeated{0};     // clips with a repeated frame
  std::atomic<int64_t> skipped_no_neighbour{0};  // start/chain frames without a neighbour in the flow range
};

// The band graph |i − j| ≤ 2 of an n-frame clip, i ≠ j: (ii, jj) int64.
std::pair<at::Tensor, at::Tensor> band_graph(int64_t n, int64_t radius = 2);

// Frame ids of one clip drawn with `rng`, or an empty vector when the draw failed (counted in stats).
std::vector<int64_t> sample_clip_frames(const TartanAirSequence& sequence, const ClipOptions& options,
                                        std::mt19937_64& rng, SamplerStats& stats);

// A whole clip: frames by sample_clip_frames (retried up to max_attempts over random sequences), loaded,
// augmented and normalised. Throws fslam::Error naming the flow thresholds when no clip can be drawn.
Clip sample_clip(const TartanAirDataset& dataset, const ClipOptions& options, std::mt19937_64& rng,
                 SamplerStats& stats);

}  // namespace fslam::data
