#include "fslam/eval/map_export.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "base_test_support.h"
#include "fslam/util/check.h"
#include "results_fixture.h"

namespace fslam::eval {
namespace {

namespace fs = std::filesystem;
using base::testing::make_temp_dir;
using testing::FixtureKeyframe;

// Keyframe 0: rotated 90° about the world z axis, centre (1, 2, 3); keyframe 7: a general pose.
std::vector<FixtureKeyframe> known_keyframes() {
  FixtureKeyframe first, second;
  first.frame_index = 0;
  first.world_from_cam = Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  first.inverse_depth = 0.5f;
  second.frame_index = 7;
  second.world_from_cam =
      Eigen::Translation3d(-0.4, 0.25, 1.5) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -1, 0.2).normalized());
  second.inverse_depth = 0.25f;
  second.colour = cv::Vec3b(255, 0, 0);
  return {first, second};
}

base::PointCloud known_cloud() {
  base::PointCloud cloud;
  cloud.points = {{0.5f, -1, 2}, {1, 1, 1}, {-3, 0.25f, 4}};
  cloud.colours = {{255, 0, 0}, {0, 255, 0}, {10, 20, 30}};
  return cloud;
}

void expect_same_pose(const Eigen::Isometry3d& actual, const Eigen::Isometry3d& expected) {
  EXPECT_LT((actual.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12) << actual.matrix() << "\nvs\n"
                                                                                << expected.matrix();
}

std::vector<double> numbers_of_line(const fs::path& path, const std::string& prefix) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(prefix, 0) != 0) continue;
    std::istringstream fields(line);
    std::vector<double> numbers;
    std::string field;
    while (fields >> field) {
      try {
        numbers.push_back(std::stod(field));
      } catch (const std::exception&) {
        numbers.push_back(NAN);  // PINHOLE, file names
      }
    }
    return numbers;
  }
  ADD_FAILURE() << "no line starting with '" << prefix << "' in " << path;
  return {};
}

// The documented conventions on a hand-computed case: images.txt holds cam_from_world = (world_from_cam)⁻¹ as
// QW QX QY QZ TX TY TZ; for keyframe 0, R_cw = R_z(−90°) → q = (cos 45°, 0, 0, −sin 45°), t = −R_cw·(1, 2, 3) =
// (−2, 1, −3); the principal point moves by +0.5 to COLMAP's corner origin.
TEST(MapExport, ColmapFilesFollowTheDocumentedConventions) {
  const fs::path dir = make_temp_dir("colmap_conventions");
  testing::write_results_dir(dir / "run", known_keyframes(), known_cloud());
  const MapExportSummary summary = export_map(read_slam_results(dir / "run"), MapFormat::kColmap, dir / "out");
  EXPECT_EQ(summary.images, 2u);
  EXPECT_EQ(summary.points, 3u);
  const fs::path sparse = dir / "out" / "sparse" / "0";
  const std::vector<double> camera = numbers_of_line(sparse / "cameras.txt", "1 ");
  ASSERT_EQ(camera.size(), 8u);
  EXPECT_EQ(camera[2], 64);  // WIDTH
  EXPECT_EQ(camera[3], 48);  // HEIGHT
  EXPECT_EQ(camera[4], 40);
  EXPECT_EQ(camera[5], 40);
  EXPECT_EQ(camera[6], 32);  // 31.5 + 0.5
  EXPECT_EQ(camera[7], 24);  // 23.5 + 0.5
  const std::vector<double> image = numbers_of_line(sparse / "images.txt", "1 ");
  ASSERT_EQ(image.size(), 10u);
  const double expected[] = {1, std::sqrt(0.5), 0, 0, -std::sqrt(0.5), -2, 1, -3, 1};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(image[i], expected[i], 1e-15) << "field " << i;
  // The 2-D points line after each image line is empty.
  std::ifstream images(sparse / "images.txt");
  std::string line, after;
  while (std::getline(images, line) && line.rfind("1 ", 0) != 0) {
  }
  ASSERT_TRUE(std::getline(images, after));
  EXPECT_EQ(after, "");
  const std::vector<double> point = numbers_of_line(sparse / "points3D.txt", "3 ");
  ASSERT_EQ(point.size(), 8u);
  EXPECT_EQ(point[1], -3);
  EXPECT_EQ(point[3], 4);
  EXPECT_EQ(point[6], 30);
  // A world point projects where our pinhole model puts it, plus COLMAP's half-pixel origin.
  const ColmapModel model = read_colmap_model(sparse);
  const Eigen::Vector3d point_in_world(1.5, 2.25, 5);
  const Eigen::Vector3d in_cam = known_keyframes()[0].world_from_cam.inverse() * point_in_world;
  const Eigen::Vector3d colmap_cam =
      model.images[0].cam_from_world_rotation * point_in_world + model.images[0].cam_from_world_translation;
  const PinholeCamera& c = model.cameras.at(model.images[0].camera_id);
  EXPECT_NEAR(c.fx * colmap_cam.x() / colmap_cam.z() + c.cx, 40 * in_cam.x() / in_cam.z() + 31.5 + 0.5, 1e-12);
  EXPECT_NEAR(c.fy * colmap_cam.y() / colmap_cam.z() + c.cy, 40 * in_cam.y() / in_cam.z() + 23.5 + 0.5, 1e-12);
  fs::remove_all(dir);
}

TEST(MapExport, ColmapRoundTripKeepsPosesImagesAndPoints) {
  const fs::path dir = make_temp_dir("colmap_round_trip");
  testing::write_results_dir(dir / "run", known_keyframes(), known_cloud());
  export_map(read_slam_results(dir / "run"), MapFormat::kColmap, dir / "out");
  const ColmapModel model = read_colmap_model(dir / "out" / "sparse" / "0");
  ASSERT_EQ(model.cameras.size(), 1u);  // the keyframes share their intrinsics
  ASSERT_EQ(model.images.size(), 2u);
  const std::vector<FixtureKeyframe> keyframes = known_keyframes();
  for (std::size_t i = 0; i < 2; ++i) {
    const ColmapImage& image = model.images[i];
    EXPECT_EQ(image.id, static_cast<int>(i) + 1);
    const Eigen::Isometry3d cam_from_world =
        Eigen::Translation3d(image.cam_from_world_translation) * image.cam_from_world_rotation;
    expect_same_pose(cam_from_world.inverse(), keyframes[i].world_from_cam);
    // The image at the camera's resolution, of the keyframe's colour.
    const cv::Mat pixels = cv::imread((dir / "out" / "images" / image.name).string(), cv::IMREAD_COLOR);
    ASSERT_EQ(pixels.cols, 64);
    ASSERT_EQ(pixels.rows, 48);
    EXPECT_EQ(pixels.at<cv::Vec3b>(20, 30), keyframes[i].colour);
  }
  EXPECT_EQ(model.images[1].name, "000007.png");
  const base::PointCloud cloud = known_cloud();
  ASSERT_EQ(model.points.points.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(model.points.points[i], cloud.points[i]);
    EXPECT_EQ(model.points.colours[i], cloud.colours[i]);
  }
  fs::remove_all(dir);
}

// transform_matrix is camera→world with the camera's y and z axes flipped (OpenGL); for keyframe 0 by hand:
// R_wc = R_z(90°) = [[0, −1, 0], [1, 0, 0], [0, 0, 1]] with columns 1 and 2 negated.
TEST(MapExport, NerfstudioRoundTripInOpenGlAxesWithDepths) {
  const fs::path dir = make_temp_dir("nerfstudio");
  testing::write_results_dir(dir / "run", known_keyframes(), known_cloud());
  const MapExportSummary summary = export_map(read_slam_results(dir / "run"), MapFormat::kNerfstudio, dir / "out");
  EXPECT_EQ(summary.images, 2u);
  const std::vector<NerfstudioFrame> frames = read_nerfstudio_transforms(dir / "out" / "transforms.json");
  ASSERT_EQ(frames.size(), 2u);
  Eigen::Matrix4d expected_first;
  expected_first << 0, 1, 0, 1, 1, 0, 0, 2, 0, 0, -1, 3, 0, 0, 0, 1;
  EXPECT_LT((frames[0].transform_matrix - expected_first).cwiseAbs().maxCoeff(), 1e-15) << frames[0].transform_matrix;
  const std::vector<FixtureKeyframe> keyframes = known_keyframes();
  for (std::size_t i = 0; i < 2; ++i) {
    const NerfstudioFrame& f = frames[i];
    Eigen::Matrix4d world_from_cam = f.transform_matrix;
    world_from_cam.col(1) *= -1;
    world_from_cam.col(2) *= -1;
    expect_same_pose(Eigen::Isometry3d(world_from_cam), keyframes[i].world_from_cam);
    EXPECT_EQ(f.camera.fx, 40);
    EXPECT_EQ(f.camera.cx, 32);
    EXPECT_EQ(f.camera.cy, 24);
    EXPECT_EQ(f.camera.width, 64);
    EXPECT_EQ(f.camera.height, 48);
    EXPECT_TRUE(fs::exists(dir / "out" / f.file_path)) << f.file_path;
    // Depth in millimetres: 1 / 0.5 = 2 m → 2000, 1 / 0.25 → 4000.
    const cv::Mat depth = cv::imread((dir / "out" / f.depth_file_path).string(), cv::IMREAD_ANYDEPTH);
    ASSERT_EQ(depth.type(), CV_16UC1) << f.depth_file_path;
    EXPECT_EQ(depth.cols, 8);
    EXPECT_EQ(depth.at<uint16_t>(3, 4), i == 0 ? 2000 : 4000);
  }
  EXPECT_EQ(frames[1].file_path, "images/000007.png");
  EXPECT_EQ(base::read_ply(dir / "out" / "cloud.ply").points.size(), 3u);
  fs::remove_all(dir);
}

TEST(MapExport, PlyRoundTripAndClearErrors) {
  const fs::path dir = make_temp_dir("ply");
  testing::write_results_dir(dir / "run", known_keyframes(), known_cloud());
  export_map(read_slam_results(dir / "run"), MapFormat::kPly, dir / "out");
  const base::PointCloud cloud = base::read_ply(dir / "out" / "cloud.ply");
  ASSERT_EQ(cloud.points.size(), 3u);
  EXPECT_EQ(cloud.points[2], known_cloud().points[2]);
  EXPECT_EQ(cloud.colours[2], known_cloud().colours[2]);
  EXPECT_THROW(parse_map_format("gltf"), Error);
  // A missing or malformed file is named.
  fs::remove(dir / "run" / "keyframes" / "cameras.txt");
  try {
    read_slam_results(dir / "run");
    ADD_FAILURE() << "no error without cameras.txt";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cameras.txt"), std::string::npos) << e.what();
  }
  base::testing::write_file(dir / "run" / "keyframes" / "cameras.txt", "0 40 40 31.5\n7 40 40 31.5 23.5 64 48\n");
  try {
    read_slam_results(dir / "run");
    ADD_FAILURE() << "no error for a short line";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cameras.txt:1"), std::string::npos) << e.what();
  }
  base::testing::write_file(dir / "run" / "cloud.ply", "ply\nformat binary_big_endian 1.0\nend_header\n");
  EXPECT_THROW(base::read_ply(dir / "run" / "cloud.ply"), Error);
  EXPECT_THROW(read_slam_results(dir / "nowhere"), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fslam::eval
