// The folder of one SLAM run (`fslam slam --output DIR`), defined once: every file's name, the keyframe files' stems
// and the lines of keyframes/cameras.txt. Written by slam/slam_outputs.cpp (config.yaml by slam/slam_run.cpp and
// Python's fslam.Slam), read by eval/slam_results.cpp (`fslam view`, `fslam export-map`) and
// eval/dataset_evaluation.cpp (`fslam evaluate`, which also reads other tools' folders holding a subset):
//   config.yaml             the resolved config of the run
//   trajectory.txt          every frame, TUM (t tx ty tz qx qy qz qw), camera→world
//   keyframes.txt           the keyframes, TUM, camera→world
//   depth/NNNNNN.npy        a keyframe's inverse depth on the grid [h, w] float32 (NNNNNN: its frame index)
//   depth/NNNNNN.png        the same, colourised (io/depth_image.h)
//   keyframes/NNNNNN.png    the keyframe's image, RGB (what the viewer and the map exports show)
//   keyframes/cameras.txt   "frame_index fx fy cx cy width height" per keyframe, in keyframes.txt's order: the
//                           pinhole intrinsics at the working resolution (pixel centres at integer coordinates)
//   cloud.ply               keyframe points that agree across neighbouring keyframes, coloured (absent with fewer
//                           than 2 keyframes)
//   stats.json              base/run_stats_file.h
//   tracking.csv            one row per tracked frame: frame_index, motion (the motion filter's grid px), keyframe,
//                           removed (0/1), redundancy_distance (grid px; empty where no test ran): slam/slam_system.h
//                           TrackedFrame
//   trajectory.png          with `--plot`: the estimate aligned to the ground truth (eval/trajectory_plot.h)
//   viewer.html             with `--view` or `fslam view`: the map and trajectory in WebGL (eval/viewer_page.h)
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace fslam::base {

// One line of keyframes/cameras.txt.
struct KeyframeCamera {
  int64_t frame_index = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  int64_t width = 0, height = 0;          // pixels
};

class RunFolder {
 public:
  // The names as a folder of another tool may hold them too (`fslam evaluate` looks for them in several places).
  static constexpr const char* kConfig = "config.yaml";
  static constexpr const char* kTrajectory = "trajectory.txt";
  static constexpr const char* kKeyframePoses = "keyframes.txt";
  static constexpr const char* kCloud = "cloud.ply";
  static constexpr const char* kStats = "stats.json";
  static constexpr const char* kTracking = "tracking.csv";

  explicit RunFolder(std::filesystem::path dir) : dir_(std::move(dir)) {}

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path config() const { return dir_ / kConfig; }
  std::filesystem::path trajectory() const { return dir_ / kTrajectory; }
  std::filesystem::path keyframe_poses() const { return dir_ / kKeyframePoses; }
  std::filesystem::path cloud() const { return dir_ / kCloud; }
  std::filesystem::path stats() const { return dir_ / kStats; }
  std::filesystem::path tracking() const { return dir_ / kTracking; }
  std::filesystem::path trajectory_plot() const { return dir_ / "trajectory.png"; }
  std::filesystem::path viewer_page() const { return dir_ / "viewer.html"; }
  std::filesystem::path depth_dir() const { return dir_ / "depth"; }
  std::filesystem::path keyframe_dir() const { return dir_ / "keyframes"; }
  std::filesystem::path cameras() const { return keyframe_dir() / "cameras.txt"; }
  std::filesystem::path inverse_depth(int64_t frame_index) const;   // depth/NNNNNN.npy
  std::filesystem::path depth_image(int64_t frame_index) const;     // depth/NNNNNN.png
  std::filesystem::path keyframe_image(int64_t frame_index) const;  // keyframes/NNNNNN.png

  // Creates the folder and its subfolders and removes the temporary files of writes a killed run left there (a
  // partial cloud.ply can be large; they are not outputs). Throws fslam::Error naming a folder it cannot create.
  void prepare() const;

 private:
  std::filesystem::path dir_;
};

// keyframes/cameras.txt: the text of `cameras`, and the file read back. The reader throws fslam::Error naming the
// file and line for a malformed line or a non-positive focal length or size.
std::string format_keyframe_cameras(const std::vector<KeyframeCamera>& cameras);
std::vector<KeyframeCamera> read_keyframe_cameras(const std::filesystem::path& path);

}  // namespace fslam::base
