#include "fslam/slam/slam_config.h"

#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

const char* kSlamDefaults = R"(input:
  height: 384               # working resolution (multiples of 8; with resize: area, the target area's sides)
  width: 512
  resize: cover             # cover (scale and centre-crop) | stretch | area (keep the aspect ratio and the area)
  crop: [0, 0]              # rows, columns removed at each border after the resize (test_tum.py: [8, 16])
  undistort_to: []          # [fx, fy, cx, cy] native px: the pinhole camera to undistort to ([] = the native one)
  rectification: []         # 9 values, row-major rotation camera -> rectified camera ([] = identity)
  stride: 1                 # every stride-th image
  start: 0                  # first image
  max_frames: -1            # -1: all
  calibration: ""           # intrinsics file for image folders and videos ("" = calibration.txt inside)
slam:
  buffer: 512               # keyframe capacity; a longer sequence stops with a message and writes what it has
  warmup: 8                 # keyframes before the initialisation
  keyframe_thresh: 4.0      # grid px: a keyframe whose neighbours are closer than twice this is removed
  beta: 0.3                 # weight of the full-motion flow in the frame distance (1 - beta: translation only)
  depth_window: 2           # the next keyframe's inverse depth: the depth_quantile of this many keyframes
  depth_quantile: 0.5       #   before the newest one (DROID-SLAM _init_next_state: median of [t1-3, t1-1))
  motion_damping: 0.0       # next keyframe's pose: exp(damping * velocity) * newest pose (test_tum.py: 0.5)
  track_stride: 1           # track every k-th frame, pose all (the final filler; test_euroc.py: 2)
motion_filter:
  thresh: 2.4               # grid px of mean flow against the last keyframe that makes a new keyframe
frontend:
  window: 25                # keyframes a new keyframe may connect to
  radius: 2                 # band edges to this many previous keyframes (+1)
  nms: 1
  thresh: 16.0              # grid px: proximity edges below this frame distance
  max_age: 20               # updates an edge lives before it becomes inactive
  max_edges: 48
  iterations: 3             # DROID-SLAM's iters1
  extra_iterations: 2       # iters2
  init_iterations: 8
  alt_corr: false           # memory-efficient correlation in the frontend too
  ba_steps: 2
  ba_ep: 0.1
  ba_lm: 1.0e-4
  ba_eta_factor: 0.2
  geometry: true            # Bi-Consistent BA (false: flow-only)
backend:
  radius: 2
  nms: 3
  thresh: 22.0
  edges_per_keyframe: 16
  passes: [7, 12]           # updates of each global pass at the end ([] = no global BA)
  every: 0                  # also one pass every N keyframes (0 = only at the end)
  ba_steps: 2
  ba_ep: 1.0e-2
  ba_lm: 1.0e-5
  ba_eta_factor: 0.2
  geometry: true
filler:
  mode: auto                # final (after the global BA, frames read again: DROID-SLAM) | online (during the run,
                            #   for live input) | auto (final for a sequence, online for a live stream)
  motion_only: true         # DROID-SLAM: keyframe depths fixed in the filler's BA (false: adjusted locally too)
  iterations: 6
  max_pending: 64           # online: non-keyframes held before they are posed against the last keyframe alone
  ba_steps: 2
  ba_ep: 0.1
  ba_lm: 1.0e-4
  ba_eta_factor: 0.2
oracle:
  fallback_depth: 0.0       # metres assumed where a posed frame has no ground-truth depth (0 = weight 0)
network:
  half_features: true       # keyframe features in fp16 when the network runs on a GPU
)";

ba::BaOptions ba_options(const io::Config& c, const std::string& section, bool has_geometry) {
  ba::BaOptions o;
  o.steps = c.get_int(section + ".ba_steps");
  o.ep = c.get_double(section + ".ba_ep");
  o.lm = c.get_double(section + ".ba_lm");
  o.eta_factor = c.get_double(section + ".ba_eta_factor");
  o.use_geometry = has_geometry ? c.get_bool(section + ".geometry") : false;
  o.implementation = ba::Implementation::kFused;
  o.fixed_poses = 1;
  return o;
}

}  // namespace

const char* slam_config_defaults() {
  return kSlamDefaults;
}

SlamOptions slam_options_from_config(const io::Config& c) {
  SlamOptions o;
  o.buffer = c.get_int("slam.buffer");
  o.warmup = c.get_int("slam.warmup");
  o.keyframe_thresh = c.get_double("slam.keyframe_thresh");
  o.beta = c.get_double("slam.beta");
  o.depth_window = c.get_int("slam.depth_window");
  o.depth_quantile = c.get_double("slam.depth_quantile");
  o.motion_damping = c.get_double("slam.motion_damping");
  o.track_stride = c.get_int("slam.track_stride");
  o.motion_thresh = c.get_double("motion_filter.thresh");
  o.frontend.window = c.get_int("frontend.window");
  o.frontend.proximity = {c.get_int("frontend.radius"), c.get_int("frontend.nms"), c.get_double("frontend.thresh")};
  o.frontend.max_age = c.get_int("frontend.max_age");
  o.frontend.max_edges = c.get_int("frontend.max_edges");
  o.frontend.iterations = c.get_int("frontend.iterations");
  o.frontend.extra_iterations = c.get_int("frontend.extra_iterations");
  o.frontend.init_iterations = c.get_int("frontend.init_iterations");
  o.frontend.ba = ba_options(c, "frontend", true);
  o.frontend_alt_corr = c.get_bool("frontend.alt_corr");
  o.backend.proximity = {c.get_int("backend.radius"), c.get_int("backend.nms"), c.get_double("backend.thresh")};
  o.backend.edges_per_keyframe = c.get_int("backend.edges_per_keyframe");
  o.backend.passes = c.get_ints("backend.passes");
  o.backend.every = c.get_int("backend.every");
  o.backend.ba = ba_options(c, "backend", true);
  o.filler.mode = parse_filler_mode(c.get_string("filler.mode"));
  o.filler.motion_only = c.get_bool("filler.motion_only");
  o.filler.iterations = c.get_int("filler.iterations");
  o.filler.max_pending = c.get_int("filler.max_pending");
  o.filler.ba = ba_options(c, "filler", false);
  o.check();
  return o;
}

data::ReaderOptions reader_options_from_config(const io::Config& c) {
  data::ReaderOptions o;
  o.height = c.get_int("input.height");
  o.width = c.get_int("input.width");
  const std::string resize = c.get_string("input.resize");
  FSLAM_CHECK(resize == "cover" || resize == "stretch" || resize == "area",
              "input.resize must be cover, stretch or area, got '", resize, "'");
  o.resize = resize == "cover"     ? data::ResizeMode::kCover
             : resize == "stretch" ? data::ResizeMode::kStretch
                                   : data::ResizeMode::kArea;
  const std::vector<int64_t> crop = c.get_ints("input.crop");
  FSLAM_CHECK(crop.size() == 2, "input.crop must be [rows, columns], got ", crop.size(), " values");
  o.crop_y = crop[0];
  o.crop_x = crop[1];
  const std::vector<double> pinhole = c.get_doubles("input.undistort_to");
  FSLAM_CHECK(pinhole.empty() || pinhole.size() == 4, "input.undistort_to must be [] or [fx, fy, cx, cy], got ",
              pinhole.size(), " values");
  if (!pinhole.empty()) o.undistort_to = std::array<double, 4>{pinhole[0], pinhole[1], pinhole[2], pinhole[3]};
  const std::vector<double> rotation = c.get_doubles("input.rectification");
  FSLAM_CHECK(rotation.empty() || rotation.size() == 9, "input.rectification must be [] or 9 values, got ",
              rotation.size());
  if (!rotation.empty()) {
    std::array<double, 9> r{};
    std::copy(rotation.begin(), rotation.end(), r.begin());
    o.rectification = r;
  }
  o.stride = c.get_int("input.stride");
  o.start = c.get_int("input.start");
  o.max_frames = c.get_int("input.max_frames");
  o.check();
  return o;
}

}  // namespace fslam::slam
