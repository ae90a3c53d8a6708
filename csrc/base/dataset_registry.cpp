#include "fslam/base/dataset_registry.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "fslam/base/euroc_sensor.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace fs = std::filesystem;
namespace {

DatasetInfo entry(Dataset id, const char* name, const char* title) {
  DatasetInfo d;
  d.id = id;
  d.name = name;
  d.title = title;
  return d;
}

// DROID-SLAM's evaluation_scripts: test_tum.py (freiburg1), test_euroc.py (all eleven), and the 7-Scenes seq-01
// list of the paper's table.
std::vector<DatasetInfo> make_datasets() {
  std::vector<DatasetInfo> out(5);
  DatasetInfo& tum = out[0] = entry(Dataset::kTum, "tum", "TUM RGB-D");
  for (const char* s : {"360", "desk", "desk2", "floor", "plant", "room", "rpy", "teddy", "xyz"})
    tum.sequences.push_back({s, std::string("rgbd_dataset_freiburg1_") + s});
  tum.ground_truth = "groundtruth.txt";
  tum.reference_cloud = "gt_cloud.ply";
  tum.depth_scale = 5000;

  DatasetInfo& euroc = out[1] = entry(Dataset::kEuroc, "euroc", "EuRoC MAV");
  for (const char* s : {"MH_01_easy", "MH_02_easy", "MH_03_medium", "MH_04_difficult", "MH_05_difficult", "V1_01_easy",
                        "V1_02_medium", "V1_03_difficult", "V2_01_easy", "V2_02_medium", "V2_03_difficult"}) {
    std::string name = s;
    name = name.substr(0, name.find('_', 3));                            // MH_01, V1_02 ...
    name.erase(std::remove(name.begin(), name.end(), '_'), name.end());  // MH01, V102
    euroc.sequences.push_back({name, s});
  }
  euroc.ground_truth = "mav0/state_groundtruth_estimate0/data.csv";
  euroc.reference_cloud = "mav0/pointcloud0/data.ply";  // the Vicon rooms' laser scans (V1, V2 only)

  DatasetInfo& eth3d = out[2] = entry(Dataset::kEth3d, "eth3d", "ETH3D SLAM");
  eth3d.sequence_marker = "groundtruth.txt";
  eth3d.marker_depth = 1;
  eth3d.ground_truth = "groundtruth.txt";
  eth3d.reference_cloud = "gt_cloud.ply";
  eth3d.depth_scale = 5000;

  DatasetInfo& seven = out[3] = entry(Dataset::kSevenScenes, "7scenes", "7-Scenes");
  for (const char* s : {"chess", "fire", "heads", "office", "pumpkin", "redkitchen", "stairs"})
    seven.sequences.push_back({s, std::string(s) + "/seq-01"});
  seven.depth_scale = 1000;

  DatasetInfo& tartanair = out[4] = entry(Dataset::kTartanAir, "tartanair", "TartanAir");
  tartanair.sequence_marker = "pose_left.txt";
  tartanair.marker_depth = 3;  // ENV/Easy/P000
  tartanair.ground_truth = "pose_left.txt";
  tartanair.reference_cloud = "gt_cloud.ply";  // `fslam synth` writes one
  return out;
}

}  // namespace

const std::vector<DatasetInfo>& datasets() {
  static const std::vector<DatasetInfo> all = make_datasets();
  return all;
}

std::string dataset_names() {
  std::string out;
  const auto& all = datasets();
  for (std::size_t k = 0; k < all.size(); ++k) out += (k == 0 ? "" : k + 1 == all.size() ? " or " : ", ") + all[k].name;
  return out;
}

const DatasetInfo& dataset_info(const std::string& name) {
  for (const DatasetInfo& d : datasets())
    if (d.name == name) return d;
  throw Error("unknown dataset '" + name + "' (expected " + dataset_names() + ")");
}

const DatasetInfo& dataset_info(Dataset id) {
  return datasets()[static_cast<std::size_t>(id)];
}

std::array<double, 4> seven_scenes_intrinsics() {
  return {585.0, 585.0, 320.0, 240.0};
}

std::array<double, 4> tartanair_intrinsics(int64_t width, int64_t height) {
  FSLAM_CHECK(width > 0 && height > 0, "TartanAir camera: image size ", width, "x", height, " is not positive");
  const double w = static_cast<double>(width), h = static_cast<double>(height);
  return {w / 2.0, w / 2.0, w / 2.0, h / 2.0};
}

fs::path euroc_mav0(const fs::path& sequence_dir) {
  return fs::is_directory(sequence_dir / "mav0") ? sequence_dir / "mav0" : sequence_dir;
}

fs::path ground_truth_path(const DatasetInfo& dataset, const fs::path& sequence_dir) {
  if (dataset.id == Dataset::kEuroc) return euroc_mav0(sequence_dir) / "state_groundtruth_estimate0" / "data.csv";
  return dataset.ground_truth.empty() ? fs::path() : sequence_dir / dataset.ground_truth;
}

Trajectory euroc_world_from_cam(const Trajectory& world_from_body, const Rigid3d& body_from_cam) {
  Trajectory cam;
  cam.source = world_from_body.source;
  for (std::size_t i = 0; i < world_from_body.size(); ++i) {
    cam.push_back(world_from_body.has_stamps() ? world_from_body.stamps[i] : NAN,
                  world_from_body.world_from_cam(i) * body_from_cam);
  }
  return cam;
}

Trajectory read_ground_truth(const DatasetInfo& dataset, const fs::path& sequence_dir,
                             const GroundTruthOptions& options) {
  FSLAM_CHECK(fs::is_directory(sequence_dir), "no sequence folder ", sequence_dir.string());
  FSLAM_CHECK(options.frame_rate > 0, "ground truth: frame_rate must be > 0, got ", options.frame_rate);
  if (dataset.id == Dataset::kSevenScenes) return read_7scenes_trajectory(sequence_dir, options.frame_rate);
  const fs::path path = ground_truth_path(dataset, sequence_dir);
  FSLAM_CHECK(fs::is_regular_file(path), "no ground truth ", path.string());
  switch (dataset.id) {
    case Dataset::kEuroc: {
      Trajectory world_from_body = read_euroc_trajectory(path);
      const fs::path sensor = euroc_mav0(sequence_dir) / "cam0" / "sensor.yaml";
      if (!options.euroc_cam0 || !fs::exists(sensor)) return world_from_body;
      const std::optional<Rigid3d> body_from_cam = read_euroc_body_from_sensor(sensor);
      FSLAM_CHECK(body_from_cam.has_value(), sensor.string(), ": no T_BS entry");
      return euroc_world_from_cam(world_from_body, *body_from_cam);
    }
    case Dataset::kTartanAir: {
      Trajectory gt = read_tartanair_trajectory(path);
      if (options.index_stamps) {
        for (std::size_t k = 0; k < gt.size(); ++k) gt.stamps.push_back(static_cast<double>(k) / options.frame_rate);
      }
      return gt;
    }
    default:
      return read_tum_trajectory(path);
  }
}

}  // namespace fslam::base
