#include "fslam/eval/dataset_evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <sstream>

#include "eval_test_support.h"
#include "fslam/eval/auc.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

using testing::make_temp_dir;
using testing::shared_data_dir;
using testing::trajectories_dir;
using testing::write_file;
namespace fs = std::filesystem;

void copy_into(const fs::path& from, const fs::path& to) {
  fs::create_directories(to.parent_path());
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
}

TEST(Auc, BothDefinitionsCountFailuresAsZero) {
  const std::vector<std::optional<double>> errors = {0.02, 0.06, 0.10, std::nullopt};
  // Normalized, τ = 8 cm: (0.75 + 0.25 + 0 + 0) / 4.
  EXPECT_NEAR(ate_auc(errors, 0.08, AucDefinition::kNormalized), 0.25, 1e-12);
  // DROID's sum in cm: (8 − 2) + (8 − 6) + 0 + 0.
  EXPECT_NEAR(ate_auc(errors, 0.08, AucDefinition::kDroidSum), 8.0, 1e-12);
  EXPECT_THROW(ate_auc(errors, 0.0), Error);
  EXPECT_THROW(ate_auc({}, 0.08), Error);
  EXPECT_THROW(parse_auc_definition("area"), Error);
}

TEST(DatasetEvaluation, TumTableWithMissingSequences) {
  const fs::path dir = make_temp_dir("tum_dataset");
  const fs::path root = dir / "root", results = dir / "results";
  copy_into(trajectories_dir() / "freiburg1_xyz-groundtruth.txt", root / "rgbd_dataset_freiburg1_xyz" / "groundtruth.txt");
  copy_into(trajectories_dir() / "freiburg1_xyz-ORB_kf_mono.txt", results / "xyz.txt");
  copy_into(trajectories_dir() / "fr1_desk2-groundtruth-subsampled.txt",
       root / "rgbd_dataset_freiburg1_desk2" / "groundtruth.txt");
  copy_into(trajectories_dir() / "fr1_desk2-vo-estimate.txt", results / "rgbd_dataset_freiburg1_desk2" / "trajectory.txt");
  copy_into(trajectories_dir() / "freiburg1_xyz-groundtruth.txt", root / "rgbd_dataset_freiburg1_room" / "groundtruth.txt");
  write_file(results / "room.txt", "1 0 0 0 0 0 0 1\n");  // no common stamps: a failure
  DatasetEvalOptions o;
  o.dataset = "tum";
  o.root = root;
  o.results = results;
  const DatasetEvaluation ev = evaluate_dataset(o);
  ASSERT_EQ(ev.sequences.size(), 9u);
  EXPECT_EQ(ev.succeeded, 2u);
  const SequenceResult& desk2 = ev.sequences[2];
  const SequenceResult& xyz = ev.sequences[8];
  ASSERT_TRUE(xyz.ok) << xyz.error;
  ASSERT_TRUE(desk2.ok) << desk2.error;
  EXPECT_EQ(xyz.pairs, 32u);
  EXPECT_NEAR(xyz.stats.rmse, 0.009754582, 1e-9);  // ../shared/data/README.md, evo_ape -as
  EXPECT_NEAR(xyz.scale, 1.105622364, 1e-9);
  EXPECT_EQ(desk2.pairs, 610u);
  EXPECT_FALSE(ev.sequences[5].ok);  // room
  EXPECT_NE(ev.sequences[5].error.find("no matching time stamps"), std::string::npos) << ev.sequences[5].error;
  EXPECT_NEAR(ev.mean_rmse, 0.5 * (xyz.stats.rmse + desk2.stats.rmse), 1e-15);
  const std::string md = to_markdown(ev);
  EXPECT_NE(md.find("| xyz | 32 | 0.010 | 1.106 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 360 | - | - | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("| avg (2/9) |"), std::string::npos) << md;
  const std::string csv = to_csv(ev);
  EXPECT_NE(csv.find("xyz,32,0.00975458"), std::string::npos) << csv;
  EXPECT_NE(csv.find("room,,,,,,,failed"), std::string::npos) << csv;
  fs::remove_all(dir);
}

TEST(DatasetEvaluation, EurocBodyFrameAndCam0Frame) {
  const fs::path dir = make_temp_dir("euroc_dataset");
  const fs::path root = dir / "root", results = dir / "results";
  const fs::path seq = root / "V1_02_medium";
  copy_into(trajectories_dir() / "V102_groundtruth.csv", seq / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  copy_into(trajectories_dir() / "V102.txt", results / "V102.txt");
  DatasetEvalOptions o;
  o.dataset = "euroc";
  o.root = root;
  o.results = results;
  // Without sensor.yaml the body-frame ground truth is used, as evo_ape euroc does.
  const DatasetEvaluation body = evaluate_dataset(o);
  ASSERT_EQ(body.sequences.size(), 11u);
  const SequenceResult& v102 = body.sequences[6];
  EXPECT_EQ(v102.name, "V102");
  ASSERT_TRUE(v102.ok) << v102.error;
  EXPECT_EQ(v102.pairs, 798u);
  EXPECT_NEAR(v102.stats.rmse, 0.083841, 5e-7);  // evo_ape euroc V102_groundtruth.csv V102.txt -as
  // With the real cam0 extrinsics (7 cm lever arm) the numbers change, and the conversion is T_WB·T_BS.
  copy_into(shared_data_dir() / "sequences" / "euroc_V1_01_micro" / "mav0" / "cam0" / "sensor.yaml",
       seq / "mav0" / "cam0" / "sensor.yaml");
  const Eigen::Matrix4d t_bs = read_euroc_sensor_extrinsics(seq / "mav0" / "cam0" / "sensor.yaml");
  EXPECT_DOUBLE_EQ(t_bs(0, 3), -0.0216401454975);
  EXPECT_DOUBLE_EQ(t_bs(1, 0), 0.999557249008);
  EXPECT_EQ(t_bs(3, 3), 1.0);
  const DatasetEvaluation cam = evaluate_dataset(o);
  ASSERT_TRUE(cam.sequences[6].ok);
  EXPECT_GT(std::abs(cam.sequences[6].stats.rmse - v102.stats.rmse), 1e-4);
  fs::remove_all(dir);
}

TEST(DatasetEvaluation, TartanAirPoseLeftIsPairedByIndex) {
  const fs::path dir = make_temp_dir("tartanair_dataset");
  const fs::path root = dir / "root", results = dir / "results";
  fs::create_directories(root / "P001");
  fs::create_directories(results);
  // Ground truth in NED (tx ty tz qx qy qz qw); the estimate in camera axes at half scale, shifted, with stamps.
  std::ostringstream gt, est;
  gt << std::setprecision(17);
  est << std::setprecision(17);
  for (int i = 0; i < 20; ++i) {
    const double n = 0.3 * i, e = std::sin(0.4 * i), d = 0.1 * i * i / 20.0;
    gt << n << ' ' << e << ' ' << d << " 0 0 0 1\n";
    est << i << ' ' << 0.5 * e + 1 << ' ' << 0.5 * d << ' ' << 0.5 * n - 2 << " 0 0 0 1\n";
  }
  write_file(root / "P001" / "pose_left.txt", gt.str());
  write_file(results / "P001.txt", est.str());
  DatasetEvalOptions o;
  o.dataset = "tartanair";
  o.root = root;
  o.results = results;
  const DatasetEvaluation ev = evaluate_dataset(o);
  ASSERT_EQ(ev.sequences.size(), 1u);
  ASSERT_TRUE(ev.sequences[0].ok) << ev.sequences[0].error;
  EXPECT_EQ(ev.sequences[0].pairs, 20u);
  EXPECT_NEAR(ev.sequences[0].stats.rmse, 0.0, 1e-9);
  EXPECT_NEAR(ev.sequences[0].scale, 2.0, 1e-9);
  fs::remove_all(dir);
}

TEST(DatasetEvaluation, Eth3dDiscoversSequencesAndReportsAuc) {
  const fs::path dir = make_temp_dir("eth3d_dataset");
  const fs::path root = dir / "root", results = dir / "results";
  copy_into(trajectories_dir() / "freiburg1_xyz-groundtruth.txt", root / "a_seq" / "groundtruth.txt");
  copy_into(trajectories_dir() / "freiburg1_xyz-rgbdslam.txt", results / "a_seq.txt");
  copy_into(trajectories_dir() / "fr2_desk_groundtruth.txt", root / "b_seq" / "groundtruth.txt");
  fs::create_directories(root / "not_a_sequence");
  DatasetEvalOptions o;
  o.dataset = "eth3d";
  o.root = root;
  o.results = results;
  const DatasetEvaluation ev = evaluate_dataset(o);
  ASSERT_EQ(ev.sequences.size(), 2u);
  EXPECT_TRUE(ev.sequences[0].ok);
  EXPECT_FALSE(ev.sequences[1].ok);
  ASSERT_TRUE(ev.auc.has_value());
  // DROID's sum, τ = 8 cm: (8 − 100·0.013389385) + 0 for the missing sequence.
  EXPECT_NEAR(*ev.auc, 8.0 - 100.0 * 0.013389385, 1e-6);
  o.dataset = "kitti";
  EXPECT_THROW(evaluate_dataset(o), Error);
  o.dataset = "tum";
  o.results = dir / "nowhere";
  EXPECT_THROW(evaluate_dataset(o), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fslam::eval
