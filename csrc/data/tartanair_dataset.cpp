#include "fslam/data/tartanair_dataset.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "fslam/base/atomic_file.h"
#include "fslam/base/dataset_registry.h"
#include "fslam/base/fnv1a.h"
#include "fslam/base/text_table.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/data/options_table.h"
#include "fslam/data/sequence.h"
#include "fslam/geom/projective.h"
#include "fslam/io/npy.h"
#include "fslam/util/check.h"
#include "image_utils.h"
#include "parallel.h"

namespace fslam::data {
namespace fs = std::filesystem;

namespace {
constexpr const char* kGraphVersion = "fslam-frame-graph-v2";  // v2: DROID-SLAM's rule (all pairs, both directions)

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// A sequence folder: image_left/ beside the dataset's ground truth (pose_left.txt).
bool is_sequence_dir(const fs::path& dir) {
  return fs::is_directory(dir / "image_left") &&
         fs::is_regular_file(base::ground_truth_path(base::dataset_info(base::Dataset::kTartanAir), dir));
}

std::vector<fs::path> find_sequence_dirs(const fs::path& root) {
  std::vector<fs::path> dirs;
  if (is_sequence_dir(root)) dirs.push_back(root);
  for (auto it = fs::recursive_directory_iterator(root, fs::directory_options::follow_directory_symlink);
       it != fs::recursive_directory_iterator(); ++it) {
    if (!it->is_directory()) continue;
    const fs::path& p = it->path();
    if (p.filename() == "image_left" || p.filename() == "depth_left") {
      it.disable_recursion_pending();
      continue;
    }
    if (is_sequence_dir(p)) dirs.push_back(p);
  }
  std::sort(dirs.begin(), dirs.end());
  return dirs;
}

TartanAirSequence load_sequence(const fs::path& root, const fs::path& dir, const TartanAirOptions& options) {
  TartanAirSequence seq;
  seq.dir = dir;
  seq.name = fs::relative(dir, root).generic_string();
  if (seq.name == ".") seq.name = dir.filename().string();
  for (const auto& entry : fs::directory_iterator(dir / "image_left")) {
    const std::string name = entry.path().filename().string();
    if (ends_with(name, "_left.png")) seq.images.push_back(entry.path());
  }
  std::sort(seq.images.begin(), seq.images.end());
  FSLAM_CHECK(!seq.images.empty(), (dir / "image_left").string(), ": empty sequence (no *_left.png)");
  for (const fs::path& image : seq.images) {
    const std::string stem = image.filename().string();
    const fs::path depth = dir / "depth_left" / (stem.substr(0, stem.size() - 4) + "_depth.npy");
    FSLAM_CHECK(fs::is_regular_file(depth), depth.string(), ": depth file missing (for ", image.string(), ")");
    seq.depths.push_back(depth);
  }
  const fs::path pose_file = base::ground_truth_path(base::dataset_info(base::Dataset::kTartanAir), dir);
  const base::Trajectory poses = base::read_tartanair_trajectory(pose_file);
  FSLAM_CHECK(poses.size() == seq.images.size(), pose_file.string(), ": ", poses.size(), " poses for ",
              seq.images.size(), " images");
  for (std::size_t i = 0; i < poses.size(); ++i) {
    base::Rigid3d pose = poses.world_from_cam(i).inverse();
    pose.translation /= options.depth_scale;
    seq.cam_from_world.push_back(pose);
  }
  const cv::Mat first = load_color_image(seq.images.front(), 0, 0);
  seq.width = first.cols;
  seq.height = first.rows;
  seq.intrinsics = base::tartanair_intrinsics(seq.width, seq.height);
  return seq;
}

std::string graph_key(const TartanAirSequence& seq, const TartanAirOptions& options) {
  std::ostringstream key;
  uint64_t h = base::fnv1a(read_all(base::ground_truth_path(base::dataset_info(base::Dataset::kTartanAir), seq.dir)));
  for (const fs::path& d : seq.depths) h = base::fnv1a(d.filename().string() + std::to_string(fs::file_size(d)), h);
  key << kGraphVersion << " frames=" << seq.images.size() << " subsample=" << options.graph_subsample
      << " min_valid=" << options.min_valid_fraction << " depth_scale=" << options.depth_scale << " hash=" << std::hex
      << h << "\n";
  return key.str();
}

at::Tensor load_depth_scaled(const fs::path& path, double depth_scale) {
  at::Tensor depth = io::read_npy(path);
  FSLAM_CHECK(depth.dim() == 2, path.string(), ": depth must be 2-D, got ", depth.sizes());
  depth = depth.to(at::kFloat).contiguous();
  // A plain loop: small element-wise ATen ops pay an OpenMP barrier each, which is slow on a loaded machine.
  float* d = depth.data_ptr<float>();
  const float inv = static_cast<float>(1.0 / depth_scale);
  for (int64_t k = 0; k < depth.numel(); ++k) d[k] = (std::isfinite(d[k]) && d[k] > 0) ? d[k] * inv : 0.f;
  return depth;
}

}  // namespace

const util::OptionTable<TartanAirOptions>& tartanair_options_table() {
  static const util::OptionTable<TartanAirOptions> table = [] {
    util::OptionTable<TartanAirOptions> t;
    t.add("depth_scale", &TartanAirOptions::depth_scale, "depths and translations divided by this",
          util::greater_than(0.0))
        .add("graph_subsample", &TartanAirOptions::graph_subsample, "pixel stride of the frame graph's depth",
             util::at_least<int64_t>(1))
        .add("min_valid_fraction", &TartanAirOptions::min_valid_fraction,
             "least fraction of in-front subsampled pixels of a frame-graph pair", util::in_range(0.0, 1.0));
    return t;
  }();
  return table;
}

void TartanAirOptions::check() const {
  tartanair_options_table().check(*this, "tartanair");
}

double clip_scale(const at::Tensor& disps, bool by_quantile) {
  if (by_quantile) return 0.7 * at::quantile(disps.flatten().to(at::kDouble), 0.98).item<double>();
  const at::Tensor above = disps.masked_select(disps > 0.01);
  return above.numel() > 0 ? above.to(at::kDouble).mean().item<double>() : 1.0;
}

const util::OptionTable<ClipOptions>& clip_options_table() {
  static const util::OptionTable<ClipOptions> table = [] {
    using util::at_least;
    using util::greater_than;
    util::OptionTable<ClipOptions> t;
    t.add("frames", &ClipOptions::frames, "frames per clip", at_least<int64_t>(2))
        .add("height", &ClipOptions::height, "crop height", util::positive_multiple_of(8))
        .add("width", &ClipOptions::width, "crop width", util::positive_multiple_of(8))
        .add("min_flow", &ClipOptions::min_flow, "least mean flow between consecutive clip frames (px)", at_least(0.0))
        .add("max_flow", &ClipOptions::max_flow, "most mean flow between consecutive clip frames (px)", at_least(0.0))
        .add("augment", &ClipOptions::augment, "colour jitter, grayscale, random scale")
        .add("normalize_by_quantile", &ClipOptions::normalize_by_quantile,
             "DPVO's quantile scale rule (false: DROID-SLAM's mean)")
        .add("min_scale", &ClipOptions::min_scale, "least random resize of the native image", greater_than(0.0))
        .add("max_scale", &ClipOptions::max_scale, "most random resize of the native image", greater_than(0.0))
        .add("max_attempts", &ClipOptions::max_attempts, "sampling attempts per clip before it is an error",
             at_least<int64_t>(1))
        .add("still_probability", &ClipOptions::still_probability,
             "probability that a clip shows one frame twice in a row (zero motion for one step)",
             util::in_range(0.0, 1.0))
        .add_rule([](const ClipOptions& o, const auto& key) {
          return o.max_flow > o.min_flow
                     ? std::string()
                     : key("max_flow") + " must exceed " + key("min_flow") + ": the flow range [" +
                           util::option_text(o.min_flow) + ", " + util::option_text(o.max_flow) + "] is empty";
        })
        .add_rule([](const ClipOptions& o, const auto& key) {
          return o.max_scale >= o.min_scale
                     ? std::string()
                     : key("max_scale") + " must be >= " + key("min_scale") + ", got [" +
                           util::option_text(o.min_scale) + ", " + util::option_text(o.max_scale) + "]";
        });
    return t;
  }();
  return table;
}

void ClipOptions::check() const {
  clip_options_table().check(*this, "clip");
}

at::Tensor compute_frame_graph(const TartanAirSequence& seq, const TartanAirOptions& options) {
  const int64_t n = static_cast<int64_t>(seq.images.size());
  const int64_t s = options.graph_subsample;
  // Depth at the pixels (s/2 + s·a, s/2 + s·b) of every frame — DROID-SLAM's [f//2::f] for f = s — with invalid
  // depth (none, or below 0.01) filled with the mean of the frame's valid subsampled depth.
  int64_t gw = 0, gh = 0;
  std::vector<std::vector<Eigen::Vector3d>> points(static_cast<size_t>(n));  // camera points of each frame's grid
  const auto& k = seq.intrinsics;
  for (int64_t f = 0; f < n; ++f) {
    const at::Tensor d = load_depth_scaled(seq.depths[static_cast<size_t>(f)], options.depth_scale)
                             .slice(0, s / 2, at::nullopt, s)
                             .slice(1, s / 2, at::nullopt, s)
                             .contiguous();
    if (f == 0) {
      gh = d.size(0);
      gw = d.size(1);
    }
    FSLAM_CHECK(d.size(0) == gh && d.size(1) == gw, seq.depths[static_cast<size_t>(f)].string(),
                ": depth size differs from the sequence's first depth map");
    const float* depth = d.data_ptr<float>();
    double sum = 0;
    int64_t count = 0;
    for (int64_t q = 0; q < gh * gw; ++q) {
      if (depth[q] >= 0.01f) {
        sum += depth[q];
        ++count;
      }
    }
    if (count == 0) continue;  // no depth at all: the frame has no points and so no pairs
    const double fill = sum / static_cast<double>(count);
    std::vector<Eigen::Vector3d>& frame = points[static_cast<size_t>(f)];
    frame.reserve(static_cast<size_t>(gh * gw));
    for (int64_t b = 0; b < gh; ++b) {
      for (int64_t a = 0; a < gw; ++a) {
        const double z = depth[b * gw + a] >= 0.01f ? depth[b * gw + a] : fill;
        const double u = s / 2 + s * a, v = s / 2 + s * b;
        frame.emplace_back((u - k[2]) / k[0] * z, (v - k[3]) / k[1] * z, z);
      }
    }
  }
  std::vector<Eigen::Isometry3d> cam_from_world(static_cast<size_t>(n));
  for (int64_t f = 0; f < n; ++f) {
    const base::Rigid3d& p = seq.cam_from_world[static_cast<size_t>(f)];
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = p.rotation.normalized().toRotationMatrix();
    t.translation() = p.translation;
    cam_from_world[static_cast<size_t>(f)] = t;
  }
  // DROID-SLAM clamps each pixel's flow at MAX_FLOW = 100 pixels of the subsampled grid.
  const double max_pixel_flow = 100.0 * static_cast<double>(s);
  // Σ over frame `from`'s points of the in-front flow magnitude into frame `to`, and how many are in front.
  auto directed = [&](int64_t from, int64_t to, double& magnitude_sum, int64_t& in_front) {
    const Eigen::Isometry3d to_from =
        cam_from_world[static_cast<size_t>(to)] * cam_from_world[static_cast<size_t>(from)].inverse();
    for (const Eigen::Vector3d& p : points[static_cast<size_t>(from)]) {
      const Eigen::Vector3d x = to_from * p;
      if (x.z() <= geom::kMinDepth * p.z()) continue;  // the homogeneous depth ratio z_j / z_i
      const double uj = k[0] * x.x() / x.z() + k[2], vj = k[1] * x.y() / x.z() + k[3];
      const double ui = k[0] * p.x() / p.z() + k[2], vi = k[1] * p.y() / p.z() + k[3];
      magnitude_sum += std::min(std::hypot(uj - ui, vj - vi), max_pixel_flow);
      ++in_front;
    }
  };
  // DROID-SLAM (data_readers/rgbd_utils.py compute_distance_matrix_flow): every pair of the sequence, the mean over
  // both directions of the in-front pixels' flow, the pair kept when at least min_valid_fraction of both directions'
  // pixels are in front. Symmetric: pair_rows[i] holds (j, flow) for j > i, frames in parallel.
  const double needed = options.min_valid_fraction * static_cast<double>(2 * gh * gw);
  std::vector<std::vector<std::pair<int64_t, double>>> pair_rows(static_cast<size_t>(n));
  parallel_chunks(n, 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      if (points[static_cast<size_t>(i)].empty()) continue;
      for (int64_t j = i + 1; j < n; ++j) {
        if (points[static_cast<size_t>(j)].empty()) continue;
        double sum = 0;
        int64_t valid = 0;
        directed(i, j, sum, valid);
        directed(j, i, sum, valid);
        if (valid > 0 && static_cast<double>(valid) >= needed) {
          pair_rows[static_cast<size_t>(i)].emplace_back(j, sum / static_cast<double>(valid));
        }
      }
    }
  });
  std::vector<std::vector<std::pair<int64_t, double>>> rows_per_frame(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    for (const auto& [j, flow] : pair_rows[static_cast<size_t>(i)]) {
      rows_per_frame[static_cast<size_t>(i)].emplace_back(j, flow);
      rows_per_frame[static_cast<size_t>(j)].emplace_back(i, flow);
    }
  }
  std::vector<double> rows;
  for (int64_t i = 0; i < n; ++i) {
    std::vector<std::pair<int64_t, double>>& row = rows_per_frame[static_cast<size_t>(i)];
    std::sort(row.begin(), row.end());
    for (const auto& [j, flow] : row) rows.insert(rows.end(), {static_cast<double>(i), static_cast<double>(j), flow});
  }
  return at::tensor(rows, at::kDouble).view({-1, 3});
}

TartanAirDataset::TartanAirDataset(const fs::path& root, Split split, const TartanAirOptions& options)
    : options_(options) {
  options.check();
  FSLAM_CHECK(fs::is_directory(root), root.string(), ": TartanAir root is not a directory");
  if (fs::is_regular_file(root / "validation.txt")) {
    for (const base::TableRow& row : base::read_table(root / "validation.txt", 1))
      options_.validation.push_back(row.fields[0]);
  }
  const std::vector<fs::path> dirs = find_sequence_dirs(root);
  FSLAM_CHECK(!dirs.empty(), root.string(), ": no TartanAir sequence (a folder with image_left/ and pose_left.txt)");
  for (const fs::path& dir : dirs) {
    std::string name = fs::relative(dir, root).generic_string();
    bool held_out = false;
    for (const std::string& v : options_.validation) held_out = held_out || name.rfind(v, 0) == 0;
    if ((split == Split::kTrain && held_out) || (split == Split::kValidation && !held_out)) continue;
    TartanAirSequence seq = load_sequence(root, dir, options_);
    // The key's hash names the files: processes with other parameters never overwrite each other's cache, and a
    // stale cache (edited poses or depth files) is simply not found.
    const std::string key = graph_key(seq, options_);
    char tag[32];
    std::snprintf(tag, sizeof(tag), "frame_graph_%016llx", static_cast<unsigned long long>(base::fnv1a(key)));
    const fs::path cache = dir / (std::string(tag) + ".npy"), key_file = dir / (std::string(tag) + ".key");
    at::Tensor graph;
    if (!options_.rebuild_graph && fs::is_regular_file(cache) && fs::is_regular_file(key_file) &&
        read_all(key_file) == key) {
      graph = io::read_npy(cache);
      seq.graph_from_cache = true;
    } else {
      graph = compute_frame_graph(seq, options_);
      try {  // a read-only dataset still works, without the cache
        io::write_npy(cache, graph);
        base::write_file_atomic(key_file, key);
      } catch (const std::exception&) {
      }
    }
    FSLAM_CHECK(graph.dim() == 2 && graph.size(1) == 3, cache.string(), ": frame graph must be [K, 3]");
    seq.graph.assign(seq.images.size(), {});
    const auto g = graph.accessor<double, 2>();
    for (int64_t r = 0; r < graph.size(0); ++r) {
      const auto i = static_cast<size_t>(g[r][0]);
      FSLAM_CHECK(i < seq.graph.size() && g[r][1] >= 0 && g[r][1] < static_cast<double>(seq.images.size()),
                  cache.string(), ": frame index out of range in row ", r);
      seq.graph[i].emplace_back(static_cast<int32_t>(g[r][1]), static_cast<float>(g[r][2]));
    }
    sequences_.push_back(std::move(seq));
  }
  FSLAM_CHECK(!sequences_.empty(), root.string(), ": no sequence in the ",
              split == Split::kValidation ? "validation" : "training", " split");
}

std::pair<at::Tensor, at::Tensor> band_graph(int64_t n, int64_t radius) {
  std::vector<int64_t> ii, jj;
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < n; ++j)
      if (i != j && std::abs(i - j) <= radius) {
        ii.push_back(i);
        jj.push_back(j);
      }
  return {at::tensor(ii, at::kLong), at::tensor(jj, at::kLong)};
}

std::vector<int64_t> sample_clip_frames(const TartanAirSequence& seq, const ClipOptions& options, std::mt19937_64& rng,
                                        SamplerStats& stats) {
  const int64_t n = static_cast<int64_t>(seq.images.size());
  // Drawn only when enabled, so that clips without it are DROID-SLAM's sampler draw for draw.
  const bool still =
      options.still_probability > 0 && std::uniform_real_distribution<double>(0, 1)(rng) < options.still_probability;
  const int64_t chain = still ? options.frames - 1 : options.frames;
  std::vector<int64_t> frames{static_cast<int64_t>(rng() % static_cast<uint64_t>(n))};
  while (static_cast<int64_t>(frames.size()) < chain) {
    const int64_t current = frames.back();
    std::vector<int64_t> forward, any;
    for (const auto& [j, flow] : seq.graph[static_cast<size_t>(current)]) {
      if (flow < options.min_flow || flow > options.max_flow) continue;
      any.push_back(j);
      if (j > current) forward.push_back(j);
    }
    const std::vector<int64_t>& pool = forward.empty() ? any : forward;
    if (pool.empty()) {
      ++stats.skipped_no_neighbour;
      return {};
    }
    frames.push_back(pool[rng() % pool.size()]);
  }
  std::vector<int64_t> sorted = frames;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
    ++stats.rejected_repeated;
    return {};
  }
  if (still) {
    // Never the first frame: the training BA fixes the first two poses for the gauge and the scale, which a pair
    // without baseline would leave undetermined.
    const auto held = chain > 1 ? 1 + static_cast<std::ptrdiff_t>(rng() % static_cast<uint64_t>(chain - 1)) : 0;
    frames.insert(frames.begin() + held + 1, frames[static_cast<size_t>(held)]);
  }
  return frames;
}

namespace {

// Colour jitter (one draw for the whole clip, as torchvision's ColorJitter on a stacked clip): brightness, contrast,
// saturation, hue (rotation of the chroma in YIQ), then optional grayscale. images [N, 3, H, W] float in [0, 255].
at::Tensor jitter(at::Tensor images, const ClipOptions& o, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  auto factor = [&](double range) { return 1.0 + range * (2 * u(rng) - 1); };
  const double b = factor(o.brightness), c = factor(o.contrast), s = factor(o.saturation);
  const double hue = o.hue * (2 * u(rng) - 1) * 2 * 3.14159265;  // radians
  const bool gray = u(rng) < o.grayscale_probability;
  const at::Tensor weights = at::tensor({0.299f, 0.587f, 0.114f}).view({1, 3, 1, 1});
  images = images * b;
  const at::Tensor mean_gray = (images * weights).sum(1, true).mean({1, 2, 3}, true);
  images = (images - mean_gray) * c + mean_gray;
  const at::Tensor luma = (images * weights).sum(1, true);
  images = (images - luma) * s + luma;
  if (hue != 0) {
    const at::Tensor to_yiq =
        at::tensor({0.299f, 0.587f, 0.114f, 0.596f, -0.274f, -0.322f, 0.211f, -0.523f, 0.312f}).view({3, 3});
    const at::Tensor from_yiq = at::linalg_inv(to_yiq);
    const float ch = static_cast<float>(std::cos(hue)), sh = static_cast<float>(std::sin(hue));
    const at::Tensor rot = at::tensor({1.f, 0.f, 0.f, 0.f, ch, -sh, 0.f, sh, ch}).view({3, 3});
    const at::Tensor m = from_yiq.matmul(rot).matmul(to_yiq);
    images = at::einsum("ij,njhw->nihw", {m, images});
  }
  if (gray) images = (images * weights).sum(1, true).expand_as(images);
  return images.clamp(0, 255);
}

}  // namespace

Clip sample_clip(const TartanAirDataset& dataset, const ClipOptions& options, std::mt19937_64& rng,
                 SamplerStats& stats) {
  options.check();
  const auto& sequences = dataset.sequences();
  std::vector<int64_t> frames;
  const TartanAirSequence* seq = nullptr;
  for (int64_t attempt = 0; attempt < options.max_attempts && frames.empty(); ++attempt) {
    seq = &sequences[rng() % sequences.size()];
    frames = sample_clip_frames(*seq, options, rng, stats);
  }
  FSLAM_CHECK(!frames.empty(), "clip sampler: no ", options.frames,
              "-frame clip with flow between consecutive frames in [", options.min_flow, ", ", options.max_flow,
              "] px after ", options.max_attempts,
              " attempts (skipped frames without neighbours: ", stats.skipped_no_neighbour.load(),
              ", clips with repeated frames: ", stats.rejected_repeated.load(), ")");
  std::uniform_real_distribution<double> u(0, 1);
  // Random scale of the native image, never below what covers the crop; then centre crop.
  const double cover =
      std::max(static_cast<double>(options.width) / seq->width, static_cast<double>(options.height) / seq->height);
  const double scale =
      options.augment ? std::max(cover, options.min_scale + (options.max_scale - options.min_scale) * u(rng)) : cover;
  ResizeCrop rc;
  rc.resized_width = std::max<int64_t>(options.width, std::llround(seq->width * scale));
  rc.resized_height = std::max<int64_t>(options.height, std::llround(seq->height * scale));
  rc.sx = static_cast<double>(rc.resized_width) / seq->width;
  rc.sy = static_cast<double>(rc.resized_height) / seq->height;
  rc.width = options.width;
  rc.height = options.height;
  rc.x0 = (rc.resized_width - rc.width) / 2;
  rc.y0 = (rc.resized_height - rc.height) / 2;
  const auto k = rc.apply(seq->intrinsics);

  const int64_t n = options.frames;
  std::vector<at::Tensor> images, disps;
  std::vector<double> poses;
  for (const int64_t f : frames) {
    const cv::Mat rgb = load_color_image(seq->images[static_cast<size_t>(f)], seq->width, seq->height);
    images.push_back(rgb_to_tensor(apply_resize_crop(rgb, rc, cv::INTER_LINEAR)));
    at::Tensor depth = load_depth_scaled(seq->depths[static_cast<size_t>(f)], dataset.options().depth_scale);
    FSLAM_CHECK(depth.size(0) == seq->height && depth.size(1) == seq->width,
                seq->depths[static_cast<size_t>(f)].string(), ": depth is ", depth.size(1), "x", depth.size(0),
                ", the images are ", seq->width, "x", seq->height);
    const cv::Mat depth_mat(static_cast<int>(depth.size(0)), static_cast<int>(depth.size(1)), CV_32F,
                            depth.data_ptr<float>());
    const at::Tensor cropped = depth_to_tensor(apply_resize_crop(depth_mat, rc, cv::INTER_NEAREST));
    float* c = cropped.data_ptr<float>();
    for (int64_t e = 0; e < cropped.numel(); ++e) c[e] = c[e] > 0 ? 1.f / c[e] : 0.f;
    disps.push_back(cropped);
    const std::array<double, 7> p = seq->cam_from_world[static_cast<size_t>(f)].to_array();  // the core's layout
    poses.insert(poses.end(), p.begin(), p.end());
  }
  Clip clip;
  at::Tensor image_batch = at::stack(images);
  if (options.augment) image_batch = jitter(image_batch.to(at::kFloat), options, rng).round().to(at::kByte);
  clip.images = image_batch;
  clip.disps = at::stack(disps);
  at::Tensor pose_t = at::tensor(poses, at::kDouble).view({n, 7});
  // Normalise the inverse depth (and the scene scale with it): disp / s, translation · s.
  FSLAM_CHECK((clip.disps > 0).any().item<bool>(), seq->name, ": clip frames have no valid depth");
  const double s = clip_scale(clip.disps, options.normalize_by_quantile);
  clip.disps = clip.disps / s;
  pose_t.slice(1, 0, 3).mul_(s);
  clip.poses = pose_t.to(at::kFloat);
  clip.scale = s;
  clip.intrinsics = at::tensor({k[0], k[1], k[2], k[3]}, at::kFloat).view({1, 4}).expand({n, 4}).contiguous();
  std::tie(clip.ii, clip.jj) = band_graph(n, 2);
  clip.sequence = seq->name;
  clip.frame_ids = frames;
  ++stats.clips;
  return clip;
}

}  // namespace fslam::data
