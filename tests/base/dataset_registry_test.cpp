#include "fslam/base/dataset_registry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "base_test_support.h"
#include "fslam/base/euroc_sensor.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

using testing::make_temp_dir;
using testing::shared_data_dir;
using testing::write_file;
namespace fs = std::filesystem;

TEST(DatasetRegistry, NamesListsAndUnknownNames) {
  ASSERT_EQ(datasets().size(), 5u);
  EXPECT_EQ(dataset_names(), "tum, euroc, eth3d, 7scenes or tartanair");
  for (const DatasetInfo& d : datasets()) {
    EXPECT_EQ(&dataset_info(d.name), &d);
    EXPECT_EQ(&dataset_info(d.id), &d);
    // A dataset either has the evaluation's list or a rule to find its sequences.
    EXPECT_NE(d.sequences.empty(), d.sequence_marker.empty()) << d.name;
  }
  EXPECT_EQ(dataset_info("tum").sequences.size(), 9u);
  EXPECT_EQ(dataset_info("tum").sequences[0].directory, "rgbd_dataset_freiburg1_360");
  EXPECT_EQ(dataset_info("euroc").sequences.size(), 11u);
  EXPECT_EQ(dataset_info("euroc").sequences[5].name, "V101");
  EXPECT_EQ(dataset_info("euroc").sequences[5].directory, "V1_01_easy");
  EXPECT_EQ(dataset_info("7scenes").sequences[6].directory, "stairs/seq-01");
  try {
    dataset_info("kitti");
    ADD_FAILURE() << "an unknown dataset was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'kitti'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("7scenes"), std::string::npos) << e.what();
  }
}

TEST(DatasetRegistry, CamerasOfTheDatasetsWithoutCalibrationFiles) {
  EXPECT_EQ(tartanair_intrinsics(640, 480), (std::array<double, 4>{320, 320, 320, 240}));
  EXPECT_EQ(tartanair_intrinsics(320, 256), (std::array<double, 4>{160, 160, 160, 128}));
  EXPECT_THROW(tartanair_intrinsics(0, 480), Error);
  EXPECT_EQ(seven_scenes_intrinsics(), (std::array<double, 4>{585, 585, 320, 240}));
  EXPECT_EQ(dataset_info(Dataset::kSevenScenes).depth_scale, 1000);
  EXPECT_EQ(dataset_info(Dataset::kTum).depth_scale, 5000);
}

// T_WC = T_WB · T_BS with the real cam0 T_BS of EuRoC V1_01; the sequence folder or its mav0 alike.
TEST(DatasetRegistry, EurocGroundTruthInTheBodyOrTheCam0Frame) {
  const fs::path dir = make_temp_dir("registry_euroc");
  fs::create_directories(dir / "mav0" / "cam0");
  fs::create_directories(dir / "mav0" / "state_groundtruth_estimate0");
  fs::copy_file(shared_data_dir() / "sequences" / "euroc_V1_01_micro" / "mav0" / "cam0" / "sensor.yaml",
                dir / "mav0" / "cam0" / "sensor.yaml");
  write_file(dir / "mav0" / "state_groundtruth_estimate0" / "data.csv",
             "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
             "1403715273262142976,0.878612,2.142470,0.947262,0.060514,-0.828459,-0.058956,-0.553641\n"
             "1403715273312143104,0.878619,2.142469,0.947259,0.060521,-0.828457,-0.058961,-0.553643\n");
  const DatasetInfo& euroc = dataset_info(Dataset::kEuroc);
  EXPECT_EQ(ground_truth_path(euroc, dir), dir / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  EXPECT_EQ(ground_truth_path(euroc, dir / "mav0"), dir / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  const Trajectory body = read_ground_truth(euroc, dir);
  GroundTruthOptions cam0_frame;
  cam0_frame.euroc_cam0 = true;
  const Trajectory cam0 = read_ground_truth(euroc, dir / "mav0", cam0_frame);
  ASSERT_EQ(body.size(), 2u);
  ASSERT_EQ(cam0.size(), 2u);
  const Rigid3d body_from_cam = *read_euroc_body_from_sensor(dir / "mav0" / "cam0" / "sensor.yaml");
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(cam0.stamps[i], body.stamps[i]);
    const Eigen::Matrix4d expected = body.matrix(i) * body_from_cam.matrix();
    EXPECT_LT((cam0.matrix(i) - expected).cwiseAbs().maxCoeff(), 1e-12) << i;
  }
  EXPECT_GT((cam0.positions[0] - body.positions[0]).norm(), 0.05);  // T_BS moves the camera ~7 cm
  fs::remove_all(dir);
}

TEST(DatasetRegistry, TartanAirStampsAndMissingFilesAreNamed) {
  const fs::path dir = make_temp_dir("registry_tartanair");
  write_file(dir / "pose_left.txt", "0 0 0 0 0 0 1\n1 0 0 0 0 0 1\n2 0 0 0 0 0 1\n");
  const DatasetInfo& tartanair = dataset_info(Dataset::kTartanAir);
  GroundTruthOptions options;
  options.frame_rate = 10;
  const Trajectory stamped = read_ground_truth(tartanair, dir, options);
  ASSERT_EQ(stamped.stamps.size(), 3u);
  EXPECT_EQ(stamped.stamps[2], 0.2);
  // NED x (forward) is the camera's z.
  EXPECT_EQ(stamped.positions[1], Eigen::Vector3d(0, 0, 1));
  options.index_stamps = false;
  EXPECT_FALSE(read_ground_truth(tartanair, dir, options).has_stamps());
  try {
    read_ground_truth(dataset_info(Dataset::kTum), dir);
    ADD_FAILURE() << "no error without groundtruth.txt";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "groundtruth.txt").string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_ground_truth(tartanair, dir / "nowhere"), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fslam::base
