#include "fslam/base/euroc_sensor.h"

#include <gtest/gtest.h>

#include <string>

#include "base_test_support.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

using testing::make_temp_dir;
using testing::shared_data_dir;
using testing::write_file;

TEST(EurocSensor, ReadsTheRealCam0Calibration) {
  const auto yaml = shared_data_dir() / "sequences" / "euroc_V1_01_micro" / "mav0" / "cam0" / "sensor.yaml";
  const EurocCamera camera = read_euroc_camera(yaml);
  EXPECT_EQ(camera.width, 752);
  EXPECT_EQ(camera.height, 480);
  EXPECT_EQ(camera.intrinsics, (std::array<double, 4>{458.654, 457.296, 367.215, 248.375}));
  ASSERT_TRUE(camera.radtan.has_value());
  EXPECT_EQ((*camera.radtan)[3], 1.76187114e-05);
  const Eigen::Matrix4d t_bs = camera.body_from_cam.matrix();
  EXPECT_EQ(t_bs(0, 3), -0.0216401454975);
  EXPECT_EQ(t_bs(2, 3), 0.00981073058949);
  EXPECT_NEAR(t_bs(0, 1), -0.999880929698, 1e-11);  // the file's 12 digits, projected onto SO(3)
  EXPECT_NEAR(t_bs(2, 0), -0.0257744366974, 1e-11);
  const std::optional<Rigid3d> body_from_cam = read_euroc_body_from_sensor(yaml);
  ASSERT_TRUE(body_from_cam.has_value());
  EXPECT_EQ(body_from_cam->matrix(), t_bs);
}

// The writer against the reader: the real cam0 calibration, and a pinhole one, read back as written.
TEST(EurocSensor, WrittenCamerasReadBackAsTheyWere) {
  const auto dir = make_temp_dir("euroc_sensor_write");
  const EurocCamera real =
      read_euroc_camera(shared_data_dir() / "sequences" / "euroc_V1_01_micro" / "mav0" / "cam0" / "sensor.yaml");
  EurocCamera pinhole = real;
  pinhole.radtan.reset();
  pinhole.width = 160;
  pinhole.intrinsics = {80.5, 80.25, 79.5, 59.5};
  for (const EurocCamera& camera : {real, pinhole}) {
    write_euroc_camera(dir / "sensor.yaml", camera);
    const EurocCamera back = read_euroc_camera(dir / "sensor.yaml");
    EXPECT_EQ(back.width, camera.width);
    EXPECT_EQ(back.height, camera.height);
    EXPECT_EQ(back.intrinsics, camera.intrinsics);
    EXPECT_EQ(back.radtan, camera.radtan);
    // 17 digits, then the reader's projection onto SO(3): equal to rounding.
    EXPECT_LT((back.body_from_cam.matrix() - camera.body_from_cam.matrix()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(read_euroc_body_from_sensor(dir / "sensor.yaml")->translation, camera.body_from_cam.translation);
  }
}

TEST(EurocSensor, MissingOrMalformedKeysAreNamed) {
  const auto dir = make_temp_dir("euroc_sensor");
  const std::string t_bs = "T_BS:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n";
  EXPECT_FALSE(read_euroc_body_from_sensor(write_file(dir / "lidar.yaml", "%YAML:1.0\nsensor_type: lidar\n")));
  const auto expect_error = [&](const std::string& text, const std::string& part) {
    const auto yaml = write_file(dir / "sensor.yaml", text);
    try {
      read_euroc_camera(yaml);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(yaml.string()), std::string::npos) << what;
      EXPECT_NE(what.find(part), std::string::npos) << what << " lacks " << part;
    }
  };
  const std::string camera = "resolution: [752, 480]\nintrinsics: [458, 457, 367, 248]\n";
  expect_error(camera, "'T_BS' missing");
  expect_error(t_bs + "intrinsics: [458, 457, 367, 248]\n", "'resolution' missing");
  expect_error(t_bs + "resolution: [752, 480]\nintrinsics: [458, 457, 367]\n", "'intrinsics' has 3 entries");
  expect_error(t_bs + "resolution: [1e9, 480]\nintrinsics: [458, 457, 367, 248]\n", "resolution");
  expect_error(t_bs + camera + "distortion_model: fisheye\n", "unsupported distortion_model 'fisheye'");
  expect_error("T_BS:\n  data: [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1]\n" + camera, "not a rotation");
  expect_error("T_BS: [\n", "invalid YAML");
  const EurocCamera pinhole = read_euroc_camera(write_file(dir / "pinhole.yaml", t_bs + camera));
  EXPECT_FALSE(pinhole.radtan.has_value());
  EXPECT_EQ(pinhole.body_from_cam.matrix(), Eigen::Matrix4d::Identity());
}

}  // namespace
}  // namespace fslam::base
