#include "fslam/eval/viewer_page.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "base_test_support.h"
#include "fslam/util/check.h"
#include "results_fixture.h"

namespace fslam::eval {
namespace {

namespace fs = std::filesystem;
using base::testing::make_temp_dir;
using testing::FixtureKeyframe;

// One red cube of 11³ points, side 1, centred at (0, 0, 4); two cameras looking at it along +z from x = ∓0.5.
constexpr double kCubeDepth = 4;
base::PointCloud red_cube() {
  base::PointCloud cloud;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      for (int k = 0; k <= 10; ++k) {
        cloud.points.emplace_back(i / 10.0f - 0.5f, j / 10.0f - 0.5f,
                                  static_cast<float>(kCubeDepth) + k / 10.0f - 0.5f);
        cloud.colours.push_back({255, 0, 0});
      }
  return cloud;
}

std::vector<FixtureKeyframe> two_cameras() {
  FixtureKeyframe left, right;
  left.frame_index = 0;
  left.world_from_cam = Eigen::Translation3d(-0.5, 0, 0) * Eigen::Isometry3d::Identity();
  right.frame_index = 1;
  right.world_from_cam = Eigen::Translation3d(0.5, 0, 0) * Eigen::Isometry3d::Identity();
  return {left, right};
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(ViewerPage, EmbedsASubsampleOfTheCloudAndNothingFromTheNetwork) {
  const fs::path dir = make_temp_dir("viewer_page");
  testing::write_results_dir(dir / "run", two_cameras(), red_cube());
  const SlamResults results = read_slam_results(dir / "run");
  ViewerOptions options;
  options.max_points = 100;
  options.title = "cube </script>";
  const ViewerPageInfo info = write_viewer_page(dir / "viewer.html", results, options);
  EXPECT_EQ(info.points_total, 1331u);
  EXPECT_EQ(info.points_shown, 100u);
  const std::string page = read_text(dir / "viewer.html");
  EXPECT_EQ(info.bytes, page.size());
  EXPECT_NE(page.find("\"points_total\": 1331"), std::string::npos);
  EXPECT_NE(page.find("cube \\u003c/script>"), std::string::npos);  // the title cannot close the data element
  EXPECT_EQ(page.find("</script>\""), std::string::npos);
  // 100 points × 12 bytes of float32 = 1200 bytes = 1600 base64 characters.
  const std::size_t points_at = page.find("\"points\": \"") + 11;
  EXPECT_EQ(page.find('"', points_at) - points_at, 1600u);
  EXPECT_NE(page.find("data:image/png;base64,"), std::string::npos);  // the keyframe images, embedded
  for (const char* external : {"http://", "https://", " src=\"", "<link"})
    EXPECT_EQ(page.find(external), std::string::npos) << external;
  options.max_points = 0;
  EXPECT_THROW(viewer_page_html(results, options), Error);
  fs::remove_all(dir);
}

// The ground truth drawn in the estimate's frame: a reference that is the estimate under a known Sim(3) maps back
// onto the estimate's positions.
TEST(ViewerPage, GroundTruthIsMappedIntoTheEstimatesFrame) {
  base::Trajectory estimate, reference;
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d p(std::cos(0.5 * i), 0.1 * i, std::sin(0.3 * i));
    estimate.push_back(i * 0.1, p, Eigen::Quaterniond::Identity());
    reference.push_back(i * 0.1, 2.5 * (rotation * p) + Eigen::Vector3d(1, -2, 3), Eigen::Quaterniond(rotation));
  }
  const base::Trajectory mapped = ground_truth_in_estimate_frame(reference, estimate);
  ASSERT_EQ(mapped.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_LT((mapped.positions[i] - estimate.positions[i]).norm(), 1e-9) << i;
    EXPECT_LT(mapped.orientations[i].angularDistance(estimate.orientations[i]), 1e-9) << i;
  }
}

// Where the page's initial view (viewer_page_template.h: eye_position, look_at, perspective) puts a world point on
// a width × height canvas: the view frames the cloud's 2–98 % box and the trajectory (here: the cube's box and the
// two camera centres), from behind and 0.45 rad above (world up = −y), at 1.15 × radius / sin(fov / 2).
Eigen::Vector2d initial_view_pixel(const Eigen::Vector3d& point, double width, double height) {
  const Eigen::Vector3d lo(-0.5, -0.5, 0), hi(0.5, 0.5, kCubeDepth + 0.5);
  const double fovy = 50 * M_PI / 180, pitch = 0.45;
  const Eigen::Vector3d target = (lo + hi) / 2, up(0, -1, 0);
  const double distance = 1.15 * ((hi - lo).norm() / 2) / std::sin(fovy / 2);
  const Eigen::Vector3d eye = target + distance * (-std::cos(pitch) * Eigen::Vector3d::UnitZ() + std::sin(pitch) * up);
  const Eigen::Vector3d z = (eye - target).normalized(), x = up.cross(z).normalized(), y = z.cross(x);
  const Eigen::Vector3d in_view(x.dot(point - eye), y.dot(point - eye), z.dot(point - eye));
  const double f = 1 / std::tan(fovy / 2);
  return {(1 + f * height / width * in_view.x() / -in_view.z()) / 2 * width,
          (1 - f * in_view.y() / -in_view.z()) / 2 * height};
}

struct PixelCount {
  int count = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
};

// Pixels within ±tolerance of `bgr` inside the box centre ± half_size.
PixelCount count_colour(const cv::Mat& image, const cv::Vec3b& bgr, const Eigen::Vector2d& centre, int half_size,
                        int tolerance = 3) {
  PixelCount result;
  for (int v = std::max(0, static_cast<int>(centre.y()) - half_size);
       v < std::min(image.rows, static_cast<int>(centre.y()) + half_size); ++v)
    for (int u = std::max(0, static_cast<int>(centre.x()) - half_size);
         u < std::min(image.cols, static_cast<int>(centre.x()) + half_size); ++u) {
      const cv::Vec3b c = image.at<cv::Vec3b>(v, u);
      if (std::abs(c[0] - bgr[0]) <= tolerance && std::abs(c[1] - bgr[1]) <= tolerance &&
          std::abs(c[2] - bgr[2]) <= tolerance) {
        ++result.count;
        result.centroid += Eigen::Vector2d(u, v);
      }
    }
  if (result.count) result.centroid /= result.count;
  return result;
}

// The page in a real browser: Debian's headless Chromium with software WebGL (SwiftShader). Skipped, visibly, where
// Chromium is not installed (scripts/setup.sh installs it).
TEST(ViewerPage, RendersTheKnownSceneInHeadlessChromium) {
  const char* configured = std::getenv("FSLAM_CHROMIUM");
  const std::string chromium = configured ? configured : "chromium";
  if (std::system(("command -v " + chromium + " >/dev/null 2>&1").c_str()) != 0)
    GTEST_SKIP() << chromium << " is not installed (apt-get install chromium, or set FSLAM_CHROMIUM)";
  const fs::path dir = make_temp_dir("viewer_chromium");
  testing::write_results_dir(dir / "run", two_cameras(), red_cube());
  write_viewer_page(dir / "viewer.html", read_slam_results(dir / "run"));
  const std::string browser = "timeout 60 " + chromium +
                              " --headless=new --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader"
                              " --disable-dev-shm-usage --hide-scrollbars --window-size=800,600 --user-data-dir=" +
                              (dir / "profile").string() + " ";
  const std::string url = "file://" + (dir / "viewer.html").string();
  // The DOM after the scripts ran: the page marks itself rendered, and writes any script error into #errors.
  ASSERT_EQ(std::system((browser + "--virtual-time-budget=2000 --dump-dom " + url + " >" + (dir / "dom.html").string() +
                         " 2>" + (dir / "dom.log").string())
                            .c_str()),
            0)
      << read_text(dir / "dom.log");
  const std::string dom = read_text(dir / "dom.html");
  EXPECT_NE(dom.find("data-status=\"rendered\""), std::string::npos) << dom.substr(0, 2000);
  EXPECT_NE(dom.find("<pre id=\"errors\"></pre>"), std::string::npos) << dom.substr(dom.find("id=\"errors\""), 500);
  EXPECT_NE(dom.find("1331 of 1331 points shown, 2 frames, 2 keyframes"), std::string::npos);
  EXPECT_NE(dom.find("<title>fslam viewer: run</title>"), std::string::npos);  // the directory's name
  ASSERT_EQ(std::system((browser + "--screenshot=" + (dir / "shot.png").string() + " " + url + " >" +
                         (dir / "shot.log").string() + " 2>&1")
                            .c_str()),
            0)
      << read_text(dir / "shot.log");
  const cv::Mat shot = cv::imread((dir / "shot.png").string(), cv::IMREAD_COLOR);
  ASSERT_EQ(shot.cols, 800);
  ASSERT_EQ(shot.rows, 600);
  // The cube: red points (3 px) around the projection of its centre, about as wide as its projected side.
  const Eigen::Vector2d cube = initial_view_pixel({0, 0, kCubeDepth}, 800, 600);
  const double cube_side = (initial_view_pixel({0.5, 0, kCubeDepth}, 800, 600) - cube).norm() * 2;
  const PixelCount red = count_colour(shot, {0, 0, 255}, cube, static_cast<int>(cube_side));
  EXPECT_GT(red.count, 500) << "cube at " << cube.transpose();
  EXPECT_LT((red.centroid - cube).norm(), 0.1 * cube_side) << red.centroid.transpose() << " vs " << cube.transpose();
  EXPECT_EQ(count_colour(shot, {0, 0, 255}, {100, 500}, 90).count, 0);  // no red far from the cube
  // The two keyframe frusta (blue) at the camera centres, the estimate (orange) between them.
  const Eigen::Vector2d left = initial_view_pixel({-0.5, 0, 0}, 800, 600);
  const Eigen::Vector2d right = initial_view_pixel({0.5, 0, 0}, 800, 600);
  EXPECT_GT(count_colour(shot, {255, 153, 77}, left, 12).count, 5) << "left camera at " << left.transpose();
  EXPECT_GT(count_colour(shot, {255, 153, 77}, right, 30).count, 5) << "right camera at " << right.transpose();
  EXPECT_GT(count_colour(shot, {25, 153, 255}, (left + right) / 2, 6).count, 3) << "trajectory";
  // Background in the corner away from the panel.
  EXPECT_EQ(shot.at<cv::Vec3b>(595, 795), cv::Vec3b(36, 30, 30));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fslam::eval
