#include "fslam/data/synth.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "fslam/base/trajectory_io.h"
#include "fslam/io/npy.h"
#include "fslam/io/ply.h"
#include "fslam/util/check.h"
#include "image_utils.h"
#include "parallel.h"

namespace fslam::data {
namespace fs = std::filesystem;

void SynthOptions::check() const {
  FSLAM_CHECK(width >= 8 && height >= 8, "synth: image size ", width, "x", height, " must be at least 8x8");
  FSLAM_CHECK(intrinsics[0] > 0 && intrinsics[1] > 0, "synth: focal lengths must be > 0");
  FSLAM_CHECK(frames >= 1, "synth: frames must be >= 1, got ", frames);
  FSLAM_CHECK(step > 0 && step < 1, "synth: step must be in (0, 1) metres, got ", step);
  FSLAM_CHECK(exposure_variation >= 0 && exposure_variation < 0.5, "synth: exposure_variation must be in [0, 0.5)");
  FSLAM_CHECK(texture_dir.empty() || fs::is_directory(texture_dir), "synth: --textures ", texture_dir.string(),
              " is not a directory");
}

namespace {

using Vec3 = Eigen::Vector3d;

uint32_t hash32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

// Lattice value in [0, 1) for integer coordinates and a seed.
double lattice(int64_t i, int64_t j, uint32_t seed) {
  const uint32_t h = hash32(static_cast<uint32_t>(i) * 0x9E3779B1U ^ hash32(static_cast<uint32_t>(j) + seed));
  return (h & 0xFFFFFF) / static_cast<double>(0x1000000);
}

double smooth(double t) {
  return t * t * (3 - 2 * t);
}

double value_noise(double x, double y, uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t i = static_cast<int64_t>(fx), j = static_cast<int64_t>(fy);
  const double ax = smooth(x - fx), ay = smooth(y - fy);
  const double a = lattice(i, j, seed), b = lattice(i + 1, j, seed);
  const double c = lattice(i, j + 1, seed), d = lattice(i + 1, j + 1, seed);
  return (1 - ay) * ((1 - ax) * a + ax * b) + ay * ((1 - ax) * c + ax * d);
}

// Fractal noise in [0, 1]; octaves whose wavelength approaches the pixel footprint (metres) fade out.
double fbm(double x, double y, double frequency, double footprint, uint32_t seed) {
  double sum = 0, weight = 0, amplitude = 1;
  for (int octave = 0; octave < 5; ++octave) {
    const double cycles_per_pixel = frequency * footprint;
    const double fade = std::clamp(1.0 - (cycles_per_pixel - 0.12) / 0.2, 0.0, 1.0);
    if (fade <= 0) break;  // every finer octave is faded out too
    sum += amplitude * fade * value_noise(x * frequency, y * frequency, seed + 977U * octave);
    weight += amplitude * fade;
    amplitude *= 0.55;
    frequency *= 2.03;
  }
  // Faded octaves are replaced by their mean (0.5), keeping the overall brightness.
  double total = 0;
  amplitude = 1;
  for (int octave = 0; octave < 5; ++octave, amplitude *= 0.55) total += amplitude;
  return (sum + 0.5 * (total - weight)) / total;
}

struct Material {
  int kind = 0;  // 0 marble, 1 checker, 2 stripes, 3 blobs, 4 image
  Vec3 colour_a, colour_b;
  double frequency = 3;  // cycles per metre of the base pattern
  double angle = 0;
  uint32_t seed = 0;
  int texture = -1;  // index into the loaded textures (kind 4)
  double pixels_per_metre = 300;
  double offset_u = 0, offset_v = 0;
};

struct Box {
  Vec3 lo, hi;
  Material faces[6];  // −x, +x, −y, +y, −z, +z
};

double soft_step(double edge, double x, double width) {
  return std::clamp((x - edge) / width + 0.5, 0.0, 1.0);
}

}  // namespace

struct SynthScene::Impl {
  SynthOptions options;
  Box room;  // seen from inside
  std::vector<Box> boxes;
  std::vector<cv::Mat> textures;  // CV_32FC3 RGB in [0, 1]
  Vec3 light_position, light_colour;
  double ambient = 0.35, light_power = 1;
  // Camera path.
  Vec3 centre, extent;  // free region for the camera: centre ± extent
  struct Wave {
    double amplitude, omega, phase;
  };
  std::array<std::vector<Wave>, 3> position_waves;
  std::vector<Wave> yaw_waves, pitch_waves, roll_waves;
  double yaw0 = 0;
  double exposure_period = 50, exposure_phase = 0;

  Vec3 albedo(const Material& m, double u, double v, double footprint) const {
    const double c = std::cos(m.angle), s = std::sin(m.angle);
    const double ru = c * u - s * v, rv = s * u + c * v;
    if (m.kind == 4 && m.texture >= 0) {
      const cv::Mat& t = textures[static_cast<size_t>(m.texture)];
      double x = (ru + m.offset_u) * m.pixels_per_metre, y = (rv + m.offset_v) * m.pixels_per_metre;
      x -= std::floor(x / t.cols) * t.cols;
      y -= std::floor(y / t.rows) * t.rows;
      const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
      const int x1 = (x0 + 1) % t.cols, y1 = (y0 + 1) % t.rows;
      const double ax = x - x0, ay = y - y0;
      auto at = [&](int yy, int xx) {
        const cv::Vec3f p = t.at<cv::Vec3f>(yy, xx);
        return Vec3(p[0], p[1], p[2]);
      };
      return (1 - ay) * ((1 - ax) * at(y0, x0) + ax * at(y0, x1)) + ay * ((1 - ax) * at(y1, x0) + ax * at(y1, x1));
    }
    const double n = fbm(ru, rv, m.frequency, footprint, m.seed);
    double mix = n;
    const double edge = std::max(0.02, footprint * m.frequency * 1.5);  // anti-aliased pattern edges
    switch (m.kind) {
      case 0:
        mix = 0.5 + 0.5 * std::sin(m.frequency * 6.2832 * ru + 6.0 * n);
        break;
      case 1: {
        const double a = std::sin(m.frequency * 3.1416 * ru), b = std::sin(m.frequency * 3.1416 * rv);
        mix = 0.7 * soft_step(0.0, a * b, edge * 3) + 0.3 * n;
        break;
      }
      case 2:
        mix = 0.65 * soft_step(0.0, std::sin(m.frequency * 6.2832 * ru), edge * 3) + 0.35 * n;
        break;
      default:
        mix = soft_step(0.5, n, 0.08 + edge);
        break;
    }
    return m.colour_a * (1 - mix) + m.colour_b * mix;
  }

  // Ray (origin o, direction d with d_cam.z = 1) → hit parameter t (z-depth), the box and face hit.
  void cast(const Vec3& o, const Vec3& d, double& t_hit, const Box*& box, int& face) const {
    t_hit = 1e30;
    box = &room;
    face = 0;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-12) continue;
      const double t = ((d[k] > 0 ? room.hi[k] : room.lo[k]) - o[k]) / d[k];
      if (t > 0 && t < t_hit) {
        t_hit = t;
        face = 2 * k + (d[k] > 0 ? 1 : 0);
      }
    }
    for (const Box& b : boxes) {
      double t_min = -1e30, t_max = 1e30;
      int axis = 0;
      for (int k = 0; k < 3; ++k) {
        const double inv = 1.0 / (std::abs(d[k]) < 1e-12 ? (d[k] < 0 ? -1e-12 : 1e-12) : d[k]);
        double t1 = (b.lo[k] - o[k]) * inv, t2 = (b.hi[k] - o[k]) * inv;
        if (t1 > t2) std::swap(t1, t2);
        if (t1 > t_min) {
          t_min = t1;
          axis = k;
        }
        t_max = std::min(t_max, t2);
      }
      if (t_min <= t_max && t_min > 1e-6 && t_min < t_hit) {
        t_hit = t_min;
        box = &b;
        face = 2 * axis + (d[axis] > 0 ? 0 : 1);  // entering through the face facing the ray
      }
    }
  }

  Vec3 shade(const Vec3& p, const Box& box, int face, double footprint, bool inside_room) const {
    const int axis = face / 2;
    Vec3 normal = Vec3::Zero();
    normal[axis] = (face % 2 == 1) ? 1.0 : -1.0;
    if (inside_room) normal = -normal;  // room walls face inwards
    const double u = p[(axis + 1) % 3], v = p[(axis + 2) % 3];
    const Vec3 a = albedo(box.faces[face], u, v, footprint);
    const Vec3 to_light = light_position - p;
    const double dist2 = to_light.squaredNorm();
    const double lambert = std::max(0.0, normal.dot(to_light) / std::sqrt(dist2));
    const Vec3 light = Vec3::Constant(ambient) + light_colour * (light_power * lambert / (1.0 + 0.04 * dist2));
    return a.cwiseProduct(light);
  }

  double value(const std::vector<Wave>& waves, double k) const {
    double sum = 0;
    for (const Wave& w : waves) sum += w.amplitude * std::sin(w.omega * k + w.phase);
    return sum;
  }

  Eigen::Isometry3d world_from_cam(int64_t frame) const {
    const double k = static_cast<double>(frame);
    Vec3 c;
    for (int a = 0; a < 3; ++a) c[a] = centre[a] + extent[a] * std::tanh(value(position_waves[a], k));
    const double yaw = yaw0 + value(yaw_waves, k), pitch = value(pitch_waves, k), roll = value(roll_waves, k);
    const Vec3 f(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
    const Vec3 down(0, 1, 0);
    Vec3 r = down.cross(f).normalized();
    Vec3 y = f.cross(r);
    const Vec3 r2 = std::cos(roll) * r + std::sin(roll) * y;
    const Vec3 y2 = f.cross(r2);
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear().col(0) = r2;
    t.linear().col(1) = y2;
    t.linear().col(2) = f;
    t.translation() = c;
    return t;
  }
};

namespace {

Vec3 random_colour(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.08, 0.95);
  return Vec3(u(rng), u(rng), u(rng));
}

Material random_material(std::mt19937_64& rng, int textures) {
  std::uniform_real_distribution<double> u(0, 1);
  Material m;
  m.kind = static_cast<int>(rng() % 4);
  // The same draws with or without textures, so that --textures changes the surfaces but not the geometry.
  const bool use_texture = u(rng) < 0.6;
  const uint64_t texture_draw = rng();
  const double pixels_per_metre = 150 + 250 * u(rng), offset_u = 10 * u(rng), offset_v = 10 * u(rng);
  if (textures > 0 && use_texture) {
    m.kind = 4;
    m.texture = static_cast<int>(texture_draw % static_cast<uint64_t>(textures));
    m.pixels_per_metre = pixels_per_metre;
    m.offset_u = offset_u;
    m.offset_v = offset_v;
  }
  m.colour_a = random_colour(rng);
  m.colour_b = random_colour(rng);
  if ((m.colour_a - m.colour_b).norm() < 0.35) m.colour_b = Vec3::Ones() - m.colour_a;  // keep contrast
  m.frequency = 1.5 + 4.5 * u(rng);
  m.angle = 3.1416 * u(rng);
  m.seed = static_cast<uint32_t>(rng());
  return m;
}

std::vector<cv::Mat> load_textures(const fs::path& dir) {
  std::vector<cv::Mat> textures;
  if (dir.empty()) return textures;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  FSLAM_CHECK(!files.empty(), "synth: --textures ", dir.string(), " holds no .png/.jpg/.bmp images");
  for (const fs::path& file : files) {
    const cv::Mat rgb = load_color_image(file, 0, 0);
    cv::Mat f;
    rgb.convertTo(f, CV_32FC3, 1.0 / 255.0);
    if (f.cols > 1024 || f.rows > 1024) {
      const double s = 1024.0 / std::max(f.cols, f.rows);
      cv::resize(f, f, cv::Size(), s, s, cv::INTER_AREA);
    }
    textures.push_back(f);
  }
  return textures;
}

}  // namespace

SynthScene::SynthScene(const SynthOptions& options, int64_t scene_index) : impl_(std::make_unique<Impl>()) {
  options.check();
  Impl& s = *impl_;
  s.options = options;
  s.textures = load_textures(options.texture_dir);
  std::mt19937_64 rng(hash32(static_cast<uint32_t>(options.seed)) * 0x9E3779B97F4A7C15ULL ^
                      (static_cast<uint64_t>(scene_index) + 1) * 0xD1B54A32D192ED03ULL);
  std::uniform_real_distribution<double> u(0, 1);
  const int n_textures = static_cast<int>(s.textures.size());

  const Vec3 half(2.2 + 2.0 * u(rng), 1.3 + 0.7 * u(rng), 2.2 + 2.0 * u(rng));
  s.room.lo = -half;
  s.room.hi = half;
  for (Material& m : s.room.faces) m = random_material(rng, n_textures);
  // The camera stays within the middle; boxes stand in the band along the walls.
  s.centre = Vec3::Zero();
  s.extent = Vec3(half.x() - 1.5, half.y() - 0.7, half.z() - 1.5);
  const int n_boxes = 5 + static_cast<int>(rng() % 6);
  for (int b = 0; b < n_boxes; ++b) {
    Box box;
    const Vec3 size(0.3 + 0.8 * u(rng), 0.3 + 1.2 * u(rng), 0.3 + 0.8 * u(rng));
    // Pick a wall (±x or ±z) and a position in the band between the wall and the camera region.
    const int wall = static_cast<int>(rng() % 4);
    const int axis = wall < 2 ? 0 : 2, other = 2 - axis;
    const double sign = wall % 2 == 0 ? -1.0 : 1.0;
    Vec3 c;
    const double band_inner = s.extent[axis] + 0.35 + size[axis] / 2;
    const double band_outer = half[axis] - 0.05 - size[axis] / 2;
    c[axis] = sign * (band_inner + (band_outer - band_inner) * u(rng));
    c[other] = (2 * u(rng) - 1) * (half[other] - size[other] / 2 - 0.05);
    const bool hanging = u(rng) < 0.25;
    c.y() = hanging ? -half.y() + size.y() / 2 + 0.2 * u(rng) : half.y() - size.y() / 2;
    box.lo = c - size / 2;
    box.hi = c + size / 2;
    for (Material& m : box.faces) m = random_material(rng, n_textures);
    s.boxes.push_back(box);
  }
  s.light_position = Vec3((2 * u(rng) - 1) * half.x() * 0.7, -half.y() + 0.3, (2 * u(rng) - 1) * half.z() * 0.7);
  s.light_colour = Vec3(0.8 + 0.4 * u(rng), 0.8 + 0.4 * u(rng), 0.8 + 0.4 * u(rng));
  s.light_power = 0.8 + 1.6 * u(rng);
  s.ambient = 0.25 + 0.3 * u(rng);

  // Path: per axis 3 sinusoids through tanh (bounded in the free region). Frequencies give a mean speed of about
  // options.step metres per frame.
  const double mean_extent = (s.extent.x() + s.extent.z()) / 2;
  const double omega0 = options.step / std::max(0.3, 0.8 * mean_extent);
  for (int a = 0; a < 3; ++a) {
    for (int w = 0; w < 3; ++w) {
      s.position_waves[a].push_back({(a == 1 ? 0.5 : 0.9) * (0.3 + 0.7 * u(rng)) / (w + 1.0),
                                     omega0 * (0.5 + u(rng)) * (w + 1), 6.2832 * u(rng)});
    }
  }
  for (int w = 0; w < 3; ++w) {
    s.yaw_waves.push_back({0.9 * (0.4 + 0.6 * u(rng)) / (w + 1.0), omega0 * (0.5 + u(rng)) * (w + 1), 6.2832 * u(rng)});
    s.pitch_waves.push_back({0.25 * u(rng) / (w + 1.0), omega0 * (0.5 + u(rng)) * (w + 1), 6.2832 * u(rng)});
    s.roll_waves.push_back({0.08 * u(rng) / (w + 1.0), omega0 * (0.5 + u(rng)) * (w + 1), 6.2832 * u(rng)});
  }
  s.yaw0 = 6.2832 * u(rng);
  s.exposure_period = 30 + 60 * u(rng);
  s.exposure_phase = 6.2832 * u(rng);
}

SynthScene::~SynthScene() = default;
SynthScene::SynthScene(SynthScene&&) noexcept = default;

base::Rigid3d SynthScene::cam_from_world(int64_t frame) const {
  const Eigen::Isometry3d c = impl_->world_from_cam(frame).inverse();
  return base::Rigid3d(Eigen::Quaterniond(c.linear()), c.translation());
}

SynthView SynthScene::render(int64_t frame) const {
  const Impl& s = *impl_;
  const double exposure =
      1.0 + s.options.exposure_variation * std::sin(6.2832 * frame / s.exposure_period + s.exposure_phase);
  return render_pose(cam_from_world(frame), exposure);
}

SynthView SynthScene::render_pose(const base::Rigid3d& cam_from_world, double exposure) const {
  const Impl& s = *impl_;
  const int64_t h = s.options.height, w = s.options.width;
  const auto& k = s.options.intrinsics;
  const Eigen::Matrix3d world_from_cam_r = cam_from_world.rotation.normalized().toRotationMatrix().transpose();
  const Vec3 origin = -(world_from_cam_r * cam_from_world.translation);
  SynthView view;
  view.image = at::empty({h, w, 3}, at::kByte);
  view.depth = at::empty({h, w}, at::kFloat);
  uint8_t* image = view.image.data_ptr<uint8_t>();
  float* depth = view.depth.data_ptr<float>();
  const double focal = std::min(std::abs(k[0]), std::abs(k[1]));
  parallel_chunks(h, 8, [&](int64_t begin, int64_t end) {
    for (int64_t v = begin; v < end; ++v) {
      for (int64_t u = 0; u < w; ++u) {
        const Vec3 ray_cam((u - k[2]) / k[0], (v - k[3]) / k[1], 1.0);
        const Vec3 d = world_from_cam_r * ray_cam;
        double t = 0;
        const Box* box = nullptr;
        int face = 0;
        s.cast(origin, d, t, box, face);
        const Vec3 p = origin + t * d;
        // Pixel footprint on the surface (metres), grown at grazing angles.
        const int axis = face / 2;
        const double cosine = std::max(0.15, std::abs(d[axis]) / d.norm());
        const double footprint = t * ray_cam.norm() / focal / cosine;
        const Vec3 colour = s.shade(p, *box, face, footprint, box == &s.room) * exposure;
        uint8_t* px = image + (v * w + u) * 3;
        for (int c = 0; c < 3; ++c) px[c] = static_cast<uint8_t>(std::clamp(colour[c] * 255.0 + 0.5, 0.0, 255.0));
        depth[v * w + u] = static_cast<float>(t);
      }
    }
  });
  view.image = view.image.permute({2, 0, 1}).contiguous();
  return view;
}

// The reference cloud: every 10th frame, every 4th pixel in x and y.
constexpr int64_t kCloudFrameStride = 10;
constexpr int64_t kCloudPixelStride = 4;

void SynthReferenceCloud::add(int64_t frame, const SynthView& view, const base::Rigid3d& cam_from_world,
                              const std::array<double, 4>& k) {
  if (frame % kCloudFrameStride != 0) return;
  const Eigen::Matrix3d world_from_cam_r = cam_from_world.rotation.normalized().toRotationMatrix().transpose();
  const Vec3 origin = -(world_from_cam_r * cam_from_world.translation);
  const at::Tensor depth = view.depth.contiguous();
  const int64_t h = depth.size(0), w = depth.size(1);
  const float* z = depth.data_ptr<float>();
  for (int64_t v = 0; v < h; v += kCloudPixelStride) {
    for (int64_t u = 0; u < w; u += kCloudPixelStride) {
      const double t = z[v * w + u];
      const Vec3 p = origin + world_from_cam_r * Vec3((u - k[2]) / k[0] * t, (v - k[3]) / k[1] * t, t);
      points_.insert(points_.end(), {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])});
    }
  }
}

void SynthReferenceCloud::write(const fs::path& ply) const {
  io::write_ply(ply, at::tensor(points_).view({-1, 3}));
}

std::vector<base::Rigid3d> write_synth_scene(const fs::path& dir, const SynthOptions& options, int64_t scene_index) {
  const SynthScene scene(options, scene_index);
  fs::create_directories(dir / "image_left");
  fs::create_directories(dir / "depth_left");
  std::vector<base::Rigid3d> poses;
  base::Trajectory world_from_cam;
  SynthReferenceCloud cloud;
  for (int64_t f = 0; f < options.frames; ++f) {
    const SynthView view = scene.render(f);
    cloud.add(f, view, scene.cam_from_world(f), options.intrinsics);
    char stem[32];
    std::snprintf(stem, sizeof(stem), "%06lld", static_cast<long long>(f));
    const cv::Mat rgb = tensor_to_rgb(view.image);
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    write_png_atomic(dir / "image_left" / (std::string(stem) + "_left.png"), bgr);
    io::write_npy(dir / "depth_left" / (std::string(stem) + "_left_depth.npy"), view.depth);
    const base::Rigid3d cam_from_world = scene.cam_from_world(f);
    poses.push_back(cam_from_world);
    world_from_cam.push_back(NAN, cam_from_world.inverse());
  }
  base::write_tartanair_trajectory(dir / "pose_left.txt", world_from_cam);
  cloud.write(dir / "gt_cloud.ply");
  return poses;
}

std::vector<fs::path> write_synth_dataset(const fs::path& output, const SynthOptions& options, int64_t scenes) {
  FSLAM_CHECK(scenes >= 1, "synth: scenes must be >= 1, got ", scenes);
  options.check();
  std::vector<fs::path> dirs;
  for (int64_t i = 0; i < scenes; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "synth_%03lld", static_cast<long long>(i));
    const fs::path dir = output / name / "Easy" / "P000";
    write_synth_scene(dir, options, i);
    dirs.push_back(dir);
  }
  return dirs;
}

}  // namespace fslam::data
