// fslam.Slam (the SLAM system fed frame by frame, as `fslam slam` runs it), fslam.SlamResult, fslam.read_sequence
// (a dataset sequence read with a config's input.* keys, as `fslam slam --input` reads it) and set_log_level.
//
// The config is resolved as `fslam slam` resolves it (runtime + slam defaults, the file, the overrides) and sets the
// process's thread count and CPU block cache from runtime.* as the CLI does, so that the same input and config give
// the same bits. filler.mode auto is final (as for a sequence in the CLI): every tracked frame is kept (copied) until
// finish() reads the non-keyframes again; filler.mode=online keeps none.
#include <ATen/ATen.h>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bindings.h"
#include "fslam/base/atomic_file.h"
#include "fslam/base/run_folder.h"
#include "fslam/base/run_stats_file.h"
#include "fslam/base/trajectory.h"
#include "fslam/data/readers.h"
#include "fslam/io/config.h"
#include "fslam/io/runtime.h"
#include "fslam/slam/flow_source_factory.h"
#include "fslam/slam/point_cloud.h"
#include "fslam/slam/slam_config.h"
#include "fslam/slam/slam_outputs.h"
#include "fslam/slam/slam_session.h"
#include "fslam/slam/slam_system.h"
#include "fslam/util/check.h"

namespace fslam::python {
namespace {

namespace fs = std::filesystem;

// The `fslam slam` config: runtime and slam defaults, then the file, then the overrides; runtime.* applied.
io::Config resolve_slam_config(const std::optional<py::object>& file, const std::vector<std::string>& overrides) {
  io::Config config(io::runtime_config_defaults() + slam::slam_config_defaults(), "defaults of 'slam'",
                    slam::slam_renamed_keys());
  if (file && !file->is_none()) config.merge_file(path_string(*file));
  config.apply_overrides(overrides);
  io::apply_runtime_options(io::runtime_options_table().read(config));
  return config;
}

// [4] float64 fx fy cx cy (or [3, 3] K) at the working resolution.
at::Tensor intrinsics_argument(const py::handle& object) {
  at::Tensor k = as_tensor(object, "intrinsics").to(at::kCPU, at::kDouble);
  if (k.dim() == 2 && k.size(0) == 3 && k.size(1) == 3) {
    k = at::stack({k[0][0], k[1][1], k[0][2], k[1][2]});
  }
  FSLAM_CHECK(k.dim() == 1 && k.size(0) == 4, "intrinsics must be [4] (fx, fy, cx, cy) or a 3x3 matrix, got ",
              k.sizes());
  return k.contiguous();
}

// A numpy array is H×W×3 (the image libraries' layout), a tensor [3, H, W] (the library's); both uint8 RGB.
at::Tensor image_argument(const py::handle& object) {
  const bool chw = THPVariable_Check(object.ptr());
  at::Tensor image = as_tensor(object, "image");
  FSLAM_CHECK(image.scalar_type() == at::kByte, "image must be uint8 RGB, got ", image.scalar_type());
  if (!chw) {
    FSLAM_CHECK(image.dim() == 3 && image.size(2) == 3, "a numpy image must be H x W x 3, got ", image.sizes());
    image = image.permute({2, 0, 1});
  }
  FSLAM_CHECK(image.dim() == 3 && image.size(0) == 3, "an image tensor must be [3, H, W], got ", image.sizes());
  return image.to(at::kCPU).clone(at::MemoryFormat::Contiguous);  // the caller may reuse its buffer
}

py::dict frame_dict(const data::Frame& frame) {
  py::dict d;
  d["image"] = frame.image;
  d["timestamp"] = frame.timestamp;
  d["intrinsics"] = frame.intrinsics;
  d["depth"] = frame.depth ? py::cast(*frame.depth) : py::none();
  d["pose"] = frame.cam_from_world ? py::cast(*frame.cam_from_world) : py::none();
  return d;
}

// A finished run: the library's result, what the output files are written from, and its point cloud on demand.
struct RunResult {
  slam::SlamResult result;
  std::string config_yaml;
  std::optional<slam::PointCloud> cloud;
  // The keyframes' working-resolution images by frame index, for keyframes/NNNNNN.png as the CLI writes them from a
  // sequence; empty with filler.mode online (no frame is kept), when the grid colours are written instead.
  std::map<int64_t, at::Tensor> keyframe_images;

  base::Trajectory trajectory() const { return slam::world_from_cam_trajectory(result); }

  at::Tensor keyframe_stack(at::Tensor slam::SlamKeyframe::*member) const {
    std::vector<at::Tensor> parts;
    for (const slam::SlamKeyframe& k : result.keyframes) parts.push_back(k.*member);
    FSLAM_CHECK(!parts.empty(), "the run has no keyframes");
    return at::stack(parts);
  }

  // As write_slam_outputs builds cloud.ply (default PointCloudOptions).
  const slam::PointCloud& point_cloud() {
    if (!cloud) {
      FSLAM_CHECK(result.keyframes.size() >= 2, "a point cloud needs two keyframes, the run has ",
                  result.keyframes.size());
      cloud = slam::filtered_point_cloud(
          keyframe_stack(&slam::SlamKeyframe::cam_from_world).to(at::kFloat), keyframe_stack(&slam::SlamKeyframe::disp),
          keyframe_stack(&slam::SlamKeyframe::intrinsics), keyframe_stack(&slam::SlamKeyframe::colour));
    }
    return *cloud;
  }

  std::vector<std::string> save(const py::object& dir) const {
    const fs::path output = path_string(dir);
    fs::create_directories(output);
    const base::RunFolder folder(output);
    base::write_file_atomic(folder.config(), config_yaml);
    std::vector<std::string> written{folder.config().string()};
    slam::KeyframeImageSource keyframe_image;
    if (!keyframe_images.empty()) keyframe_image = [this](int64_t index) { return keyframe_images.at(index); };
    for (const fs::path& p : slam::write_slam_outputs(output, result, {}, keyframe_image).written) {
      written.push_back(p.string());
    }
    return written;
  }
};

class Slam {
 public:
  Slam(const std::optional<py::object>& config_file, const std::optional<py::object>& weights,
       const std::string& flow_source, const std::optional<std::string>& device,
       const std::vector<std::string>& overrides)
      : config_(resolve_slam_config(config_file, device ? with_device(overrides, *device) : overrides)),
        source_(slam::make_flow_source(
            flow_source, weights && !weights->is_none() ? path_string(*weights) : std::string(), config_)),
        // The frames can be kept for finish(): filler.mode auto is final.
        session_(slam::slam_options_from_config(config_), source_, /*frames_readable_again=*/true, "fslam.Slam"),
        keep_frames_(session_.options().filler.mode == slam::FillerMode::kFinal) {}

  bool track(const py::object& image, double timestamp, const py::object& intrinsics, const py::object& depth,
             const py::object& pose) {
    FSLAM_CHECK(!finished_, "track() after finish(): make a new fslam.Slam for another run");
    data::Frame frame;
    frame.index = frame.source_index = session_.frames();
    frame.timestamp = timestamp;
    frame.image = image_argument(image);
    frame.intrinsics = intrinsics_argument(intrinsics);
    if (!depth.is_none()) {
      frame.depth = as_tensor(depth, "depth").to(at::kCPU, at::kFloat).clone(at::MemoryFormat::Contiguous);
      FSLAM_CHECK(
          frame.depth->dim() == 2 && frame.depth->size(0) == frame.height() && frame.depth->size(1) == frame.width(),
          "depth must be [H, W] = [", frame.height(), ", ", frame.width(), "], got ", frame.depth->sizes());
    }
    if (!pose.is_none()) {
      frame.cam_from_world = as_tensor(pose, "pose").to(at::kCPU, at::kDouble).clone(at::MemoryFormat::Contiguous);
      FSLAM_CHECK(frame.cam_from_world->dim() == 1 && frame.cam_from_world->size(0) == 7,
                  "pose must be [7] world→camera (tx, ty, tz, qx, qy, qz, qw), got ", frame.cam_from_world->sizes());
    }
    py::gil_scoped_release release;
    const bool more = session_.add(frame);
    if (keep_frames_) kept_.push_back(frame);
    return more;
  }

  std::shared_ptr<RunResult> finish() {
    FSLAM_CHECK(session_.frames() > 0, "finish() before any track()");
    FSLAM_CHECK(!finished_, "finish() was called already; its result is Slam.result");
    auto run = std::make_shared<RunResult>();
    {
      py::gil_scoped_release release;
      run->result = session_.finish([this](int64_t index) {
        FSLAM_CHECK(index >= 0 && index < static_cast<int64_t>(kept_.size()), "frame ", index, " was not tracked");
        return kept_[index];
      });
    }
    run->config_yaml = config_.dump();
    if (!kept_.empty()) {
      for (const slam::SlamKeyframe& k : run->result.keyframes)
        run->keyframe_images[k.frame_index] = kept_[k.frame_index].image;
    }
    kept_.clear();
    finished_ = true;
    result_ = run;
    return run;
  }

  std::vector<std::string> save(const py::object& dir) const {
    FSLAM_CHECK(result_ != nullptr, "save() before finish()");
    return result_->save(dir);
  }

  std::shared_ptr<RunResult> result() const { return result_; }
  std::string config() const { return config_.dump(); }
  int64_t frames() const { return session_.frames(); }
  int64_t keyframes() const { return session_.keyframes(); }
  bool stopped() const { return session_.stopped(); }
  std::string message() const { return session_.message(); }
  std::string flow_source() const { return source_->name(); }

 private:
  static std::vector<std::string> with_device(std::vector<std::string> overrides, const std::string& device) {
    overrides.push_back("runtime.device=" + device);
    return overrides;
  }

  io::Config config_;
  std::shared_ptr<slam::FlowSource> source_;
  slam::SlamSession session_;
  bool keep_frames_;               // filler.mode final
  std::vector<data::Frame> kept_;  // then every frame, read again by finish()
  bool finished_ = false;
  std::shared_ptr<RunResult> result_;
};

}  // namespace

void bind_slam(py::module_& m) {
  m.def("set_log_level", &io::set_log_level, py::arg("level"),
        "The library's log level: trace, debug, info (the default), warn, error, critical or off.");

  py::class_<slam::SlamKeyframe>(m, "Keyframe", "One keyframe of a finished run; its tensors are the library's own.")
      .def_readonly("frame_index", &slam::SlamKeyframe::frame_index, "index of the frame among the tracked ones")
      .def_readonly("timestamp", &slam::SlamKeyframe::timestamp)
      .def_readonly("pose", &slam::SlamKeyframe::cam_from_world, "[7] float64 world→camera tx ty tz qx qy qz qw")
      .def_readonly("disp", &slam::SlamKeyframe::disp, "[h, w] float32 inverse depth on the 1/8 grid")
      .def_readonly("intrinsics", &slam::SlamKeyframe::intrinsics, "[4] float32 fx fy cx cy of the 1/8 grid")
      .def_readonly("colour", &slam::SlamKeyframe::colour, "[3, h, w] uint8 RGB on the grid");

  py::class_<RunResult, std::shared_ptr<RunResult>>(m, "SlamResult", "What fslam.Slam.finish() returns.")
      .def_property_readonly("trajectory", &RunResult::trajectory,
                             "every frame's pose as a fslam.Trajectory (camera→world, as trajectory.txt)")
      .def_property_readonly(
          "timestamps",
          [](const RunResult& r) {
            std::vector<double> stamps;
            for (const slam::FramePose& p : r.result.frames) stamps.push_back(p.timestamp);
            return at::tensor(stamps, at::kDouble);
          },
          "[N] float64 every frame's timestamp")
      .def_property_readonly(
          "poses",
          [](const RunResult& r) {
            std::vector<at::Tensor> poses;
            for (const slam::FramePose& p : r.result.frames) poses.push_back(p.cam_from_world.to(at::kCPU));
            FSLAM_CHECK(!poses.empty(), "the run posed no frame");
            return at::stack(poses);
          },
          "[N, 7] float64 every frame's world→camera pose (the library's convention)")
      .def_property_readonly(
          "is_keyframe",
          [](const RunResult& r) {
            std::vector<uint8_t> flags;
            for (const slam::FramePose& p : r.result.frames) flags.push_back(p.keyframe ? 1 : 0);
            return at::tensor(flags, at::kByte).to(at::kBool);
          },
          "[N] bool")
      .def_property_readonly(
          "keyframes", [](const RunResult& r) { return r.result.keyframes; },
          "list of fslam.Keyframe (tensors shared with the result, not copied)")
      .def_property_readonly(
          "keyframe_poses", [](const RunResult& r) { return r.keyframe_stack(&slam::SlamKeyframe::cam_from_world); },
          "[K, 7] float64 world→camera")
      .def_property_readonly(
          "keyframe_disps", [](const RunResult& r) { return r.keyframe_stack(&slam::SlamKeyframe::disp); },
          "[K, h, w] float32 inverse depth on the grid")
      .def_property_readonly(
          "keyframe_intrinsics", [](const RunResult& r) { return r.keyframe_stack(&slam::SlamKeyframe::intrinsics); },
          "[K, 4] float32 grid intrinsics (the working resolution's / 8)")
      .def_property_readonly(
          "point_cloud",
          [](RunResult& r) {
            const slam::PointCloud& cloud = r.point_cloud();
            return py::make_tuple(cloud.points, cloud.colors);
          },
          "(points [P, 3] float32 world, colours [P, 3] uint8): the points of cloud.ply")
      .def_property_readonly(
          "stats",
          [](const RunResult& r) {
            return py::module_::import("json").attr("loads")(base::format_run_stats(r.result.stats));
          },
          "the run statistics of stats.json, as a dict")
      .def_property_readonly(
          "tracking",
          [](const RunResult& r) {
            std::vector<int64_t> index;
            std::vector<double> motion, distance;
            std::vector<uint8_t> keyframe, removed;
            for (const slam::TrackedFrame& f : r.result.tracked) {
              index.push_back(f.frame_index);
              motion.push_back(f.motion);
              keyframe.push_back(f.keyframe ? 1 : 0);
              removed.push_back(f.removed ? 1 : 0);
              distance.push_back(f.redundancy_distance);
            }
            py::dict out;
            out["frame_index"] = at::tensor(index, at::kLong);
            out["motion"] = at::tensor(motion, at::kDouble);
            out["keyframe"] = at::tensor(keyframe, at::kByte).to(at::kBool);
            out["removed"] = at::tensor(removed, at::kByte).to(at::kBool);
            out["redundancy_distance"] = at::tensor(distance, at::kDouble);
            return out;
          },
          "tracking.csv as a dict of [T] tensors, one entry per tracked frame: frame_index, motion (the motion "
          "filter's grid px), keyframe, removed (bool), redundancy_distance (grid px, NaN where no test ran)")
      .def_property_readonly(
          "complete", [](const RunResult& r) { return r.result.complete; },
          "False when the keyframe buffer filled up (stats['message'] says why)")
      .def("save", &RunResult::save, py::arg("dir"),
           "Writes config.yaml and the files of `fslam slam` (trajectory.txt, keyframes.txt, depth/, keyframes/, "
           "cloud.ply, stats.json, tracking.csv) into dir; returns their paths.")
      .def("__len__", [](const RunResult& r) { return r.result.frames.size(); });

  py::class_<Slam>(m, "Slam", R"(Online monocular SLAM fed frame by frame, as `fslam slam` runs a sequence.

config: a configs/slam/*.yaml file (None: the defaults); overrides: ["key.sub=value", ...] as on the command line;
flow_source: "network" (needs weights: a training checkpoint or a .fslam file), "classical" (OpenCV's DIS optical
flow, no weights: classical.* keys) or "oracle" (ground-truth flow: every frame needs depth and pose); device: "cpu", "cuda", "cuda:N" or "auto" (None: the config's runtime.device).)")
      .def(py::init<const std::optional<py::object>&, const std::optional<py::object>&, const std::string&,
                    const std::optional<std::string>&, const std::vector<std::string>&>(),
           py::arg("config") = py::none(), py::arg("weights") = py::none(), py::arg("flow_source") = "network",
           py::arg("device") = py::none(), py::arg("overrides") = std::vector<std::string>{})
      .def("track", &Slam::track, py::arg("image"), py::arg("timestamp"), py::arg("intrinsics"),
           py::arg("depth") = py::none(), py::arg("pose") = py::none(),
           R"(Tracks the next frame; False once the system stopped (keyframe buffer full).

image: H x W x 3 uint8 numpy array or [3, H, W] uint8 tensor, RGB at the working resolution (H, W multiples of 8);
intrinsics: [4] fx, fy, cx, cy (or 3x3 K) at that resolution; depth: [H, W] metres, pose: [7] world→camera
tx ty tz qx qy qz qw (the oracle's ground truth). Inputs are copied.)")
      .def("finish", &Slam::finish, "Global BA, the remaining frames posed; returns the fslam.SlamResult.")
      .def("save", &Slam::save, py::arg("dir"), "The finished run's files (SlamResult.save).")
      .def_property_readonly("result", &Slam::result, "the fslam.SlamResult of finish(), or None")
      .def_property_readonly("config", &Slam::config, "the resolved config (YAML), as the CLI's config.yaml")
      .def_property_readonly("frames", &Slam::frames)
      .def_property_readonly("keyframes", &Slam::keyframes)
      .def_property_readonly("stopped", &Slam::stopped)
      .def_property_readonly("message", &Slam::message)
      .def_property_readonly("flow_source", &Slam::flow_source);

  py::class_<data::Sequence, std::shared_ptr<data::Sequence>>(m, "Sequence",
                                                              "A dataset sequence read frame by frame (lazily).")
      .def("__len__", &data::Sequence::size)
      .def(
          "__getitem__",
          [](data::Sequence& s, int64_t index) {
            if (index < 0) index += s.size();
            if (index < 0 || index >= s.size()) throw py::index_error("frame index out of range");
            return frame_dict(s.read(index));
          },
          "dict(image [3, H, W] uint8, timestamp, intrinsics [4] float64, depth [H, W] float32 | None, "
          "pose [7] float64 world→camera | None): the arguments of Slam.track")
      .def_property_readonly("name", &data::Sequence::name)
      .def_property_readonly("height", &data::Sequence::height)
      .def_property_readonly("width", &data::Sequence::width);

  m.def(
      "read_sequence",
      [](const py::object& path, const std::optional<py::object>& config, const std::vector<std::string>& overrides,
         bool load_depth) {
        const io::Config resolved = resolve_slam_config(config, overrides);
        data::ReaderOptions reader = slam::reader_options_from_config(resolved);
        reader.load_depth = load_depth;
        return std::shared_ptr<data::Sequence>(
            data::open_sequence(path_string(path), reader, resolved.get_string("input.calibration")));
      },
      py::arg("path"), py::arg("config") = py::none(), py::arg("overrides") = std::vector<std::string>{},
      py::arg("load_depth") = false,
      "Opens a sequence (layout detected as `fslam slam --input`) at the working resolution of the config's "
      "input.* keys; load_depth for the oracle.");
}

}  // namespace fslam::python
