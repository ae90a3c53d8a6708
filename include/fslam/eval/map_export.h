// A SLAM run's keyframes and map in the formats that Gaussian-splatting and NeRF pipelines read (`fslam export-map`).
//
// COLMAP text model (https://colmap.github.io/format.html), DIR/sparse/0/ + DIR/images/:
//   cameras.txt   CAMERA_ID PINHOLE WIDTH HEIGHT fx fy cx cy, one camera per distinct set of intrinsics
//   images.txt    IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then an empty line for the 2-D points; (q, t) is
//                 cam_from_world: x_cam = R(q)·x_world + t (COLMAP's projection from world to camera coordinates)
//   points3D.txt  POINT3D_ID X Y Z R G B ERROR, empty tracks (the points come from the depth maps, not matches)
//   COLMAP puts the centre of the upper-left pixel at (0.5, 0.5) (its docs, "Camera Models" and "FAQ"); ours is at
//   (0, 0), so cx, cy are written plus 0.5.
// nerfstudio (https://docs.nerf.studio/quickstart/data_conventions.html), DIR/transforms.json + images/ + depths/:
//   per frame file_path, transform_matrix (camera→world in OpenGL axes: x right, y up, z back, i.e. the OpenCV
//   camera→world rotation with columns 1 and 2 negated), fl_x fl_y cx cy w h (cx, cy plus 0.5: nerfstudio also puts
//   pixel centres at +0.5) and depth_file_path: 16-bit PNG depth in millimetres of the map's units (nerfstudio's
//   default depth_unit_scale_factor 1e-3), on the SLAM grid, 0 where the inverse depth is below 1/65.535;
//   ply_file_path: the cloud (splatfacto's initial points).
// ply: DIR/cloud.ply, the filtered, coloured cloud.
// Images are the keyframe images resized to the working resolution (cv::resize's half-pixel convention, the one
// of the grid's 8×8 colour averages). Every file is written atomically.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "fslam/eval/slam_results.h"

namespace fslam::eval {

enum class MapFormat { kColmap, kNerfstudio, kPly };
MapFormat parse_map_format(const std::string& name);  // "colmap", "nerfstudio", "ply"; throws naming the value

struct MapExportSummary {
  std::vector<std::filesystem::path> written;
  std::size_t images = 0, points = 0;
};

MapExportSummary export_map(const SlamResults& results, MapFormat format, const std::filesystem::path& dir);

// A COLMAP text model as the files hold it (corner-origin principal point).
struct ColmapImage {
  int id = 0, camera_id = 0;
  Eigen::Quaterniond cam_from_world_rotation;
  Eigen::Vector3d cam_from_world_translation;
  std::string name;
};
struct ColmapModel {
  std::map<int, PinholeCamera> cameras;
  std::vector<ColmapImage> images;
  base::PointCloud points;
};
// Reads cameras.txt (PINHOLE only), images.txt and points3D.txt of `dir`; errors name the file and line.
ColmapModel read_colmap_model(const std::filesystem::path& dir);

// One frame of a transforms.json as the file holds it.
struct NerfstudioFrame {
  std::string file_path, depth_file_path;
  Eigen::Matrix4d transform_matrix;  // camera→world, OpenGL axes
  PinholeCamera camera;              // fl_x fl_y cx cy w h
};
std::vector<NerfstudioFrame> read_nerfstudio_transforms(const std::filesystem::path& path);

}  // namespace fslam::eval
