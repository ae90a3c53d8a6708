#include "fslam/eval/dataset_evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <sstream>

#include "base_test_support.h"
#include "fslam/base/euroc_sensor.h"
#include "fslam/base/ply.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/eval/auc.h"
#include "fslam/util/check.h"
#include "seven_scenes_test_support.h"

namespace fslam::eval {
namespace {

using base::testing::make_temp_dir;
using base::testing::shared_data_dir;
using base::testing::trajectories_dir;
using base::testing::write_file;
namespace fs = std::filesystem;

// est → gt similarity used to place estimates in their own gauge: gt = s·R·est + t.
Similarity3 test_gauge() {
  Similarity3 s;
  s.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -1.0, 0.4).normalized()).toRotationMatrix();
  s.translation = Eigen::Vector3d(1.5, -0.3, 2.0);
  s.scale = 0.8;
  return s;
}

Eigen::Vector3d to_est(const Eigen::Vector3d& gt) {
  const Similarity3 s = test_gauge();
  return s.rotation.transpose() * (gt - s.translation) / s.scale;
}

// The ground-truth trajectory mapped into the estimate's gauge (stamps, orientations kept consistent).
base::Trajectory to_est(const base::Trajectory& gt) {
  base::Trajectory est = gt;
  const Eigen::Quaterniond q(test_gauge().rotation.transpose());
  for (std::size_t i = 0; i < est.size(); ++i) {
    est.positions[i] = to_est(gt.positions[i]);
    est.orientations[i] = (q * gt.orientations[i]).normalized();
  }
  return est;
}

// Positions as double: the reference numbers below are computed from these exact values.
void write_ascii_cloud(const fs::path& path, const std::vector<Eigen::Vector3d>& points) {
  base::write_ply(path, base::PointCloud{points, {}}, base::PlyEncoding::kAscii, base::PlyScalar::kDouble);
}

void copy_into(const fs::path& from, const fs::path& to) {
  fs::create_directories(to.parent_path());
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
}

// The area under "number of sequences with ATE <= x" on [0, τ], integrated numerically (midpoint rule).
double cumulative_curve_area_cm(const std::vector<std::optional<double>>& errors_m, double tau_cm) {
  const int steps = 80000;
  double area = 0;
  for (int i = 0; i < steps; ++i) {
    const double x = (i + 0.5) * tau_cm / steps;
    for (const auto& e : errors_m) area += (e && 100 * *e <= x) ? tau_cm / steps : 0.0;
  }
  return area;
}

TEST(Auc, Eth3dAreaUnderTheCumulativeCurveCountsFailuresAsZero) {
  const std::vector<std::optional<double>> errors = {0.02, 0.06, 0.10, std::nullopt, 0.0123};
  // ETH3D, τ = 8 cm: (8 − 2) + (8 − 6) + 0 + 0 + (8 − 1.23), the curve's area in cm × sequences.
  EXPECT_NEAR(ate_auc(errors, 0.08, AucDefinition::kEth3d), 14.77, 1e-12);
  EXPECT_NEAR(ate_auc(errors, 0.08), cumulative_curve_area_cm(errors, 8.0), 1e-3);
  // Normalized: the same area over its maximum 5 · 8 cm.
  EXPECT_NEAR(ate_auc(errors, 0.08, AucDefinition::kNormalized), 14.77 / 40.0, 1e-12);
  EXPECT_THROW(ate_auc(errors, 0.0), Error);
  EXPECT_THROW(ate_auc({}, 0.08), Error);
  EXPECT_EQ(parse_auc_definition("eth3d"), AucDefinition::kEth3d);
  EXPECT_EQ(parse_auc_definition("droid"), AucDefinition::kEth3d);
  EXPECT_EQ(parse_auc_definition("normalized"), AucDefinition::kNormalized);
  EXPECT_THROW(parse_auc_definition("area"), Error);
}

TEST(DatasetEvaluation, TumTableWithMissingSequences) {
  const fs::path dir = make_temp_dir("tum_dataset");
  const fs::path root = dir / "root", results = dir / "results";
  copy_into(trajectories_dir() / "freiburg1_xyz-groundtruth.txt",
            root / "rgbd_dataset_freiburg1_xyz" / "groundtruth.txt");
  copy_into(trajectories_dir() / "freiburg1_xyz-ORB_kf_mono.txt", results / "xyz.txt");
  copy_into(trajectories_dir() / "fr1_desk2-groundtruth-subsampled.txt",
            root / "rgbd_dataset_freiburg1_desk2" / "groundtruth.txt");
  copy_into(trajectories_dir() / "fr1_desk2-vo-estimate.txt",
            results / "rgbd_dataset_freiburg1_desk2" / "trajectory.txt");
  copy_into(trajectories_dir() / "freiburg1_xyz-groundtruth.txt",
            root / "rgbd_dataset_freiburg1_room" / "groundtruth.txt");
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
  const std::optional<base::Rigid3d> body_from_cam =
      base::read_euroc_body_from_sensor(seq / "mav0" / "cam0" / "sensor.yaml");
  ASSERT_TRUE(body_from_cam.has_value());
  const Eigen::Matrix4d t_bs = body_from_cam->matrix();
  EXPECT_DOUBLE_EQ(t_bs(0, 3), -0.0216401454975);
  EXPECT_NEAR(t_bs(1, 0), 0.999557249008, 1e-11);  // the file's 12 digits, projected onto SO(3)
  EXPECT_EQ(t_bs(3, 3), 1.0);
  // By default the body frame stays (DROID-SLAM's test_euroc.py, evo); euroc_cam0 converts.
  EXPECT_NEAR(evaluate_dataset(o).sequences[6].stats.rmse, v102.stats.rmse, 1e-12);
  o.euroc_cam0 = true;
  const DatasetEvaluation cam = evaluate_dataset(o);
  ASSERT_TRUE(cam.sequences[6].ok);
  EXPECT_GT(std::abs(cam.sequences[6].stats.rmse - v102.stats.rmse), 1e-4);
  fs::remove_all(dir);
}

TEST(DatasetEvaluation, TartanAirPoseLeftInTheDatasetLayout) {
  const fs::path dir = make_temp_dir("tartanair_dataset");
  const fs::path root = dir / "root", results = dir / "results";
  const fs::path seq = root / "abandonedfactory" / "Easy" / "P001";
  fs::create_directories(seq);
  fs::create_directories(results / "abandonedfactory_Easy_P001");
  // Ground truth in NED (tx ty tz qx qy qz qw); the estimate in camera axes at half scale, shifted, with stamps.
  std::ostringstream gt, est;
  gt << std::setprecision(17);
  est << std::setprecision(17);
  for (int i = 0; i < 20; ++i) {
    const double n = 0.3 * i, e = std::sin(0.4 * i), d = 0.1 * i * i / 20.0;
    gt << n << ' ' << e << ' ' << d << " 0 0 0 1\n";
    est << i / 30.0 << ' ' << 0.5 * e + 1 << ' ' << 0.5 * d << ' ' << 0.5 * n - 2 << " 0 0 0 1\n";
  }
  write_file(seq / "pose_left.txt", gt.str());
  // The estimate's stamps are frame index / 30 (the data layer's), so the ground truth gets the same stamps.
  write_file(results / "abandonedfactory_Easy_P001" / "trajectory.txt", est.str());
  DatasetEvalOptions o;
  o.dataset = "tartanair";
  o.root = root;
  o.results = results;
  DatasetEvaluation ev = evaluate_dataset(o);
  ASSERT_EQ(ev.sequences.size(), 1u);
  EXPECT_EQ(ev.sequences[0].name, "abandonedfactory/Easy/P001");
  ASSERT_TRUE(ev.sequences[0].ok) << ev.sequences[0].error;
  EXPECT_EQ(ev.sequences[0].pairs, 20u);
  EXPECT_NEAR(ev.sequences[0].stats.rmse, 0.0, 1e-9);
  EXPECT_NEAR(ev.sequences[0].scale, 2.0, 1e-9);
  // A wrong frame rate pairs the wrong frames (or none): the ATE no longer vanishes.
  o.frame_rate = 10;
  ev = evaluate_dataset(o);
  EXPECT_TRUE(!ev.sequences[0].ok || ev.sequences[0].stats.rmse > 1e-3);
  fs::remove_all(dir);
}

TEST(DatasetEvaluation, SevenScenesPosesKeyframesMapAndFps) {
  const fs::path dir = make_temp_dir("7scenes_dataset");
  const fs::path root = dir / "root", results = dir / "results";
  const fs::path seq = root / "chess" / "seq-01";
  testing::write_seven_scenes_sequence(seq, 30, {0, 10, 20});
  // The estimate: every frame at stamps k / 30, in a Sim(3) gauge; keyframes: every third frame.
  const base::Trajectory gt = base::read_7scenes_trajectory(seq, 30.0);
  fs::create_directories(results / "chess");
  base::write_tum_trajectory(results / "chess" / "trajectory.txt", to_est(gt));
  std::vector<std::size_t> keyframe_indices;
  for (std::size_t k = 0; k < gt.size(); k += 3) keyframe_indices.push_back(k);
  base::write_tum_trajectory(results / "chess" / "keyframes.txt", to_est(gt.subset(keyframe_indices)));
  // The dense map: the wall the depth maps see (frames 0, 10, 20 at pixel stride 4), 5 cm in front of it.
  std::vector<Eigen::Vector3d> cloud;
  for (int k : {0, 10, 20})
    for (const Eigen::Vector3d& p : testing::seven_scenes_wall_points(k, 4))
      cloud.push_back(to_est(p - Eigen::Vector3d(0, 0, 0.05)));
  write_ascii_cloud(results / "chess" / "cloud.ply", cloud);
  write_file(results / "chess" / "stats.json", "{\"frames\": 30, \"keyframes\": 10, \"fps\": 17.5}");
  DatasetEvalOptions o;
  o.dataset = "7scenes";
  o.root = root;
  o.results = results;
  o.fusion.frame_stride = 1;
  o.fusion.voxel_size = 0;
  DatasetEvaluation ev = evaluate_dataset(o);
  ASSERT_EQ(ev.sequences.size(), 7u);  // chess ... stairs, seq-01
  const SequenceResult& chess = ev.sequences[0];
  EXPECT_EQ(chess.name, "chess");
  EXPECT_EQ(chess.directory, "chess/seq-01");
  ASSERT_TRUE(chess.ok) << chess.error;
  EXPECT_EQ(chess.pairs, 30u);
  EXPECT_NEAR(chess.stats.rmse, 0.0, 1e-9);
  EXPECT_NEAR(chess.scale, 0.8, 1e-9);
  // The map: found automatically (cloud.ply), aligned by the ATE's Sim(3): every point 5 cm from the wall.
  ASSERT_TRUE(ev.has_map);
  ASSERT_TRUE(chess.map.has_value()) << chess.map_error;
  EXPECT_NEAR(chess.map->accuracy, 0.05, 1e-9);
  EXPECT_NEAR(chess.map->completion, 0.05, 1e-9);
  EXPECT_NEAR(chess.map->chamfer, 0.05, 1e-9);
  EXPECT_EQ(ev.map_succeeded, 1u);
  EXPECT_FALSE(ev.sequences[1].map.has_value());  // fire: no run
  ASSERT_TRUE(chess.run.has_value());
  EXPECT_EQ(*chess.run->fps, 17.5);
  const std::string md = to_markdown(ev);
  EXPECT_NE(md.find("| sequence | pairs | ATE RMSE [m] | scale | Acc. | Comp. | Cf. | FPS |"), std::string::npos) << md;
  EXPECT_NE(md.find("| chess | 30 | 0.000 | 0.800 | 0.050 | 0.050 | 0.050 | 17.5 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| fire | - | - | - | - | - | - | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("| avg (1/7) | | 0.000 | | 0.050 | 0.050 | 0.050 | 17.5 |"), std::string::npos) << md;
  const std::string csv = to_csv(ev);
  EXPECT_NE(csv.find(",accuracy_m,completion_m,chamfer_m,accuracy_rmse_m,completion_rmse_m,chamfer_rmse_m,frames,"
                     "keyframes,fps\n"),
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find(",ok,0.05"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",30,10,17.5\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("fire,,,,,,,failed,,,,,,,,,\n"), std::string::npos) << csv;
  // Keyframes only: 10 poses.
  o.keyframes = true;
  ev = evaluate_dataset(o);
  ASSERT_TRUE(ev.sequences[0].ok) << ev.sequences[0].error;
  EXPECT_EQ(ev.sequences[0].pairs, 10u);
  EXPECT_NEAR(ev.sequences[0].stats.rmse, 0.0, 1e-9);
  EXPECT_NE(to_markdown(ev).find("keyframes only"), std::string::npos);
  // A wrong reference cloud path is a map failure, listed, while the ATE stands.
  o.reference_cloud = "missing.ply";
  ev = evaluate_dataset(o);
  EXPECT_TRUE(ev.sequences[0].ok);
  EXPECT_FALSE(ev.sequences[0].map.has_value());
  EXPECT_NE(to_markdown(ev).find("(map): no reference cloud"), std::string::npos) << to_markdown(ev);
  fs::remove_all(dir);
}

TEST(DatasetEvaluation, EurocMapAgainstThePointcloud0Scan) {
  const fs::path dir = make_temp_dir("euroc_map");
  const fs::path root = dir / "root", results = dir / "results";
  const fs::path seq = root / "V1_02_medium";
  copy_into(trajectories_dir() / "V102_groundtruth.csv", seq / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  // The estimate: the ground truth in another gauge, every 10th pose, with EuRoC's seconds stamps.
  const base::Trajectory gt = base::read_euroc_trajectory(seq / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  std::vector<std::size_t> every_10th;
  for (std::size_t k = 0; k < gt.size(); k += 10) every_10th.push_back(k);
  fs::create_directories(results / "V102");
  base::write_tum_trajectory(results / "V102" / "trajectory.txt", to_est(gt.subset(every_10th)));
  // The scan: a floor grid in its own frame, placed 1 m up by pointcloud0/sensor.yaml's T_BS.
  std::vector<Eigen::Vector3d> scan, cloud;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) scan.emplace_back(-2 + 0.1 * i, -2 + 0.1 * j, 0.0);
  for (const Eigen::Vector3d& p : scan) cloud.push_back(to_est(p + Eigen::Vector3d(0, 0, 1.0 + 0.03)));
  fs::create_directories(seq / "mav0" / "pointcloud0");
  write_ascii_cloud(seq / "mav0" / "pointcloud0" / "data.ply", scan);
  write_file(seq / "mav0" / "pointcloud0" / "sensor.yaml",
             "sensor_type: pointcloud\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, 0.0,\n"
             "         0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n");
  write_ascii_cloud(results / "V102" / "cloud.ply", cloud);
  DatasetEvalOptions o;
  o.dataset = "euroc";
  o.root = root;
  o.results = results;
  o.sequences = {"V1_02_medium"};
  o.map = true;
  const DatasetEvaluation ev = evaluate_dataset(o);
  ASSERT_EQ(ev.sequences.size(), 1u);
  const SequenceResult& r = ev.sequences[0];
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.stats.rmse, 0.0, 1e-6);  // 9-decimal stamps and 17-digit values
  ASSERT_TRUE(r.map.has_value()) << r.map_error;
  EXPECT_NEAR(r.map->accuracy, 0.03, 1e-6);
  EXPECT_NEAR(r.map->completion, 0.03, 1e-6);
  EXPECT_NEAR(r.map->accuracy_rmse, 0.03, 1e-6);
  // A sensor.yaml without T_BS leaves the scan where it is: 1.03 m away, clipped at 0.5.
  write_file(seq / "mav0" / "pointcloud0" / "sensor.yaml", "sensor_type: pointcloud\n");
  const DatasetEvaluation as_is = evaluate_dataset(o);
  ASSERT_TRUE(as_is.sequences[0].map.has_value()) << as_is.sequences[0].map_error;
  EXPECT_NEAR(as_is.sequences[0].map->accuracy, 0.5, 1e-12);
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
  const std::string csv = to_csv(ev);
  EXPECT_NE(csv.find("\nauc,,6.6610615"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",,,,,eth3d\n"), std::string::npos) << csv;
  EXPECT_NE(to_markdown(ev).find("AUC 6.661 (ETH3D: area under the cumulative ATE curve up to 8.0 cm"),
            std::string::npos)
      << to_markdown(ev);
  o.dataset = "kitti";
  EXPECT_THROW(evaluate_dataset(o), Error);
  o.dataset = "tum";
  o.results = dir / "nowhere";
  EXPECT_THROW(evaluate_dataset(o), Error);
  fs::remove_all(dir);
}

// The oracle demo's sub-millimetre ATE must not print as 0.000; millimetres and more keep 3 decimals.
TEST(DatasetEvaluation, MarkdownShowsSubMillimetreDistancesWithSignificantDigits) {
  DatasetEvaluation ev;
  ev.dataset = "tartanair";
  ev.alignment = "sim3";
  for (const double rmse : {4.97e-5, 0.0123, 3e-13}) {
    SequenceResult r;
    r.name = "seq" + std::to_string(ev.sequences.size());
    r.ok = true;
    r.pairs = 150;
    r.stats.rmse = rmse;
    ev.sequences.push_back(r);
  }
  ev.succeeded = 3;
  ev.mean_rmse = 0.000497;
  const std::string md = to_markdown(ev);
  EXPECT_NE(md.find("| seq0 | 150 | 0.0000497 | 1.000 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| seq1 | 150 | 0.012 | 1.000 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| seq2 | 150 | 0.000 | 1.000 |"), std::string::npos) << md;  // floating-point noise
  EXPECT_NE(md.find("| avg (3/3) | | 0.000497 | |"), std::string::npos) << md;
}

}  // namespace
}  // namespace fslam::eval
