#include "fslam/base/trajectory_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "base_test_support.h"
#include "fslam/base/text_table.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

using testing::make_temp_dir;
using testing::trajectories_dir;
using testing::write_file;

// Expects `f` to throw fslam::Error whose message contains every one of `parts`.
template <typename F>
void expect_error(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    const std::string what = e.what();
    for (const std::string& part : parts) EXPECT_NE(what.find(part), std::string::npos) << what << " lacks " << part;
  }
}

TEST(TrajectoryIo, ReadsTumGroundTruthWithComments) {
  const auto path = trajectories_dir() / "freiburg1_xyz-groundtruth.txt";
  EXPECT_EQ(detect_trajectory_format(path), TrajectoryFormat::kTum);
  const Trajectory t = read_trajectory(path);
  ASSERT_EQ(t.size(), 3000u);
  ASSERT_EQ(t.stamps.size(), 3000u);
  // First data line: 1305031098.6659 1.3563 0.6305 1.6380 0.6132 0.5962 -0.3311 -0.3986
  EXPECT_DOUBLE_EQ(t.stamps[0], 1305031098.6659);
  EXPECT_DOUBLE_EQ(t.positions[0].x(), 1.3563);
  EXPECT_DOUBLE_EQ(t.positions[0].z(), 1.6380);
  const double norm = std::sqrt(0.6132 * 0.6132 + 0.5962 * 0.5962 + 0.3311 * 0.3311 + 0.3986 * 0.3986);
  EXPECT_NEAR(t.orientations[0].x(), 0.6132 / norm, 1e-15);
  EXPECT_NEAR(t.orientations[0].w(), -0.3986 / norm, 1e-15);
  // The strict (evo) reader accepts the same file.
  EXPECT_EQ(read_tum_trajectory(path, /*strict=*/true).size(), 3000u);
}

TEST(TrajectoryIo, ReadsEurocCsvWithNanosecondStampsAndWFirstQuaternion) {
  const auto path = trajectories_dir() / "V102_groundtruth.csv";
  EXPECT_EQ(detect_trajectory_format(path), TrajectoryFormat::kEuroc);
  const Trajectory t = read_trajectory(path);
  EXPECT_EQ(t.size(), 16702u);
  // 1403715524907143168,0.515356,1.996773,0.971104,0.161996,0.789985,-0.205376,0.554528,...
  EXPECT_DOUBLE_EQ(t.stamps[0], 1403715524907143168.0 / 1e9);
  EXPECT_DOUBLE_EQ(t.positions[0].y(), 1.996773);
  const double norm = std::sqrt(0.161996 * 0.161996 + 0.789985 * 0.789985 + 0.205376 * 0.205376 + 0.554528 * 0.554528);
  EXPECT_NEAR(t.orientations[0].w(), 0.161996 / norm, 1e-15);
  EXPECT_NEAR(t.orientations[0].x(), 0.789985 / norm, 1e-15);
  EXPECT_NEAR(t.orientations[0].z(), 0.554528 / norm, 1e-15);
}

TEST(TrajectoryIo, ReadsKittiPosesWithoutStamps) {
  const auto path = trajectories_dir() / "KITTI_00_gt.txt";
  EXPECT_EQ(detect_trajectory_format(path), TrajectoryFormat::kKitti);
  const Trajectory t = read_trajectory(path);
  EXPECT_EQ(t.size(), 4541u);
  EXPECT_FALSE(t.has_stamps());
  // Row 2: ... -4.690294e-02 ... -2.839928e-02 ... 8.586941e-01
  EXPECT_DOUBLE_EQ(t.positions[1].x(), -4.690294e-02);
  EXPECT_DOUBLE_EQ(t.positions[1].y(), -2.839928e-02);
  EXPECT_DOUBLE_EQ(t.positions[1].z(), 8.586941e-01);
  const Eigen::Matrix3d r = t.orientations[1].toRotationMatrix();
  EXPECT_NEAR(r(0, 1), 5.272628e-04, 1e-6);
  EXPECT_NEAR(r(2, 0), 2.066324e-03, 1e-6);
  EXPECT_EQ(detect_trajectory_format(trajectories_dir() / "KITTI_00_SPTAM.txt"), TrajectoryFormat::kKitti);
}

TEST(TrajectoryIo, ReadsTartanAirPosesInNedAndReordersTheAxes) {
  const auto dir = make_temp_dir("tartanair");
  // Pose 1: position (1, 2, 3) NED, rotation 90° about the NED x axis (qx = sin 45°, qw = cos 45°).
  const double h = std::sqrt(0.5);
  const auto path = write_file(dir / "pose_left.txt",
                               "0 0 0 0 0 0 1\n1 2 3 " + std::to_string(h) + " 0 0 " + std::to_string(h) + "\n");
  EXPECT_EQ(detect_trajectory_format(path), TrajectoryFormat::kTartanair);
  const Trajectory t = read_trajectory(path);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_FALSE(t.has_stamps());
  EXPECT_EQ(t.positions[1], Eigen::Vector3d(2, 3, 1));  // [1, 2, 0]
  // NED x becomes the camera-convention z axis: the rotation is now about z.
  EXPECT_NEAR(t.orientations[1].z(), h, 1e-6);
  EXPECT_NEAR(t.orientations[1].x(), 0.0, 1e-12);
  EXPECT_NEAR(t.orientations[1].w(), h, 1e-6);
}

TEST(TrajectoryIo, TolerantTumAcceptsTabsCommasBlankLinesAndTrailingSpace) {
  const auto dir = make_temp_dir("tum_tolerant");
  const std::string text =
      "# comment\n"
      "1.0\t1 2 3  0 0 0 1   \n"
      "\n"
      "  # indented comment\n"
      "2.0,4,5,6,0,0,1,0\r\n"
      "3.0 7 8 9 0 0 0 1\n";
  const auto path = write_file(dir / "t.txt", text);
  const Trajectory t = read_tum_trajectory(path);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t.stamps[1], 2.0);
  EXPECT_EQ(t.positions[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(t.orientations[1].z(), 1.0);
  // Strict (evo): the tab makes line 2 one field short.
  expect_error([&] { read_tum_trajectory(path, true); }, {"t.txt:2:", "expected 8 fields"});
  const auto trailing = write_file(dir / "trailing.txt", "1 1 2 3 0 0 0 1 \n");
  expect_error([&] { read_tum_trajectory(trailing, true); }, {"trailing.txt:1:", "got 9"});
  EXPECT_EQ(read_tum_trajectory(trailing, false).size(), 1u);
}

TEST(TrajectoryIo, DetectsNanosecondStampsInTumFiles) {
  const auto dir = make_temp_dir("tum_ns");
  const auto path =
      write_file(dir / "ns.txt", "1403715524907143168 0 0 0 0 0 0 1\n1403715524957143040 1 0 0 0 0 0 1\n");
  const Trajectory t = read_trajectory(path);
  EXPECT_DOUBLE_EQ(t.stamps[0], 1403715524907143168.0 / 1e9);
  EXPECT_NEAR(t.stamps[1] - t.stamps[0], 0.05, 1e-6);
  const Trajectory seconds = read_tum_trajectory(path, false, StampUnit::kSeconds);
  EXPECT_DOUBLE_EQ(seconds.stamps[0], 1403715524907143168.0);
}

TEST(TrajectoryIo, BadFilesNameFileAndLine) {
  const auto dir = make_temp_dir("bad");
  const auto columns = write_file(dir / "columns.txt", "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n");
  expect_error([&] { read_trajectory(columns, {TrajectoryFormat::kTum}); },
               {"columns.txt:2:", "expected 8 fields", "got 7"});
  const auto text = write_file(dir / "text.txt", "1 0 0 0 0 0 0 1\n2 0 abc 0 0 0 0 1\n");
  expect_error([&] { read_trajectory(text); }, {"text.txt:2:", "field 3", "'abc'", "not a number"});
  const auto empty = write_file(dir / "empty.txt", "");
  expect_error([&] { read_trajectory(empty); }, {"empty.txt", "no poses"});
  const auto comments = write_file(dir / "comments.txt", "# nothing\n\n");
  expect_error([&] { read_trajectory(comments, {TrajectoryFormat::kTum}); }, {"comments.txt", "no poses"});
  expect_error([&] { read_trajectory(dir / "missing.txt"); }, {"missing.txt", "does not exist"});
  const auto odd = write_file(dir / "odd.txt", "1 2 3 4 5\n");
  expect_error([&] { read_trajectory(odd); }, {"odd.txt", "line 1 has 5 fields"});
  const auto csv = write_file(dir / "short.csv", "#h\n1403715524907143168,1,2,3,1,0,0\n");
  expect_error([&] { read_trajectory(csv); }, {"short.csv:2:", ">= 8"});
  const auto kitti = write_file(dir / "kitti.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 x 0\n");
  expect_error([&] { read_trajectory(kitti); }, {"kitti.txt:2:", "'x'"});
  const auto zero_q = write_file(dir / "zero_q.txt", "1 0 0 0 0 0 0 0\n");
  expect_error([&] { read_trajectory(zero_q); }, {"zero_q.txt:1:", "quaternion"});
  const auto nan = write_file(dir / "nan.txt", "1 nan 0 0 0 0 0 1\n");
  expect_error([&] { read_trajectory(nan); }, {"nan.txt:1:", "not finite"});
  // Finite components whose norm overflows gave a NaN orientation (tests/fuzz, tum_trajectory target).
  const auto huge_q = write_file(dir / "huge_q.txt", "1 0 0 0 1e200 1e200 0 1\n");
  expect_error([&] { read_trajectory(huge_q); }, {"huge_q.txt:1:", "quaternion norm overflows"});
  expect_error([] { parse_trajectory_format("ply"); }, {"'ply'"});
}

TEST(TrajectoryIo, WriteThenReadRoundTrips) {
  const auto dir = make_temp_dir("roundtrip");
  Trajectory t;
  t.push_back(1305031098.6659, Eigen::Vector3d(0.1, -2.0 / 3.0, 1e-7), Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5));
  t.push_back(1305031098.7, Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond(1, 0, 0, 0));
  write_tum_trajectory(dir / "out.txt", t);
  const Trajectory back = read_tum_trajectory(dir / "out.txt", /*strict=*/true);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_NEAR(back.stamps[0], t.stamps[0], 1e-9);
  EXPECT_EQ(back.positions[0], t.positions[0]);
  EXPECT_NEAR(back.orientations[0].angularDistance(t.orientations[0]), 0.0, 1e-12);
}

// Every format's writer against its reader: the 17-digit formats to the last bit, TartanAir to its 13 digits.
TEST(TrajectoryIo, EveryWriterIsReadBackByItsReader) {
  const auto dir = make_temp_dir("writers");
  Trajectory t;
  t.push_back(1403715524.907143168, Eigen::Vector3d(0.1, -2.0 / 3.0, 1e-7),
              Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())));
  t.push_back(1403715524.957143, Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5));
  const auto expect_same_poses = [&](const Trajectory& back, double tolerance) {
    ASSERT_EQ(back.size(), t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_LE((back.positions[i] - t.positions[i]).cwiseAbs().maxCoeff(), tolerance);
      EXPECT_LE(back.orientations[i].angularDistance(t.orientations[i]), 2 * tolerance + 1e-15);
    }
  };
  write_euroc_trajectory(dir / "euroc.csv", t);
  const Trajectory euroc = read_trajectory(dir / "euroc.csv");
  expect_same_poses(euroc, 0.0);
  EXPECT_NEAR(euroc.stamps[0], t.stamps[0], 1e-9);  // integer nanoseconds
  write_kitti_trajectory(dir / "kitti.txt", t);
  EXPECT_EQ(detect_trajectory_format(dir / "kitti.txt"), TrajectoryFormat::kKitti);
  const Trajectory kitti = read_trajectory(dir / "kitti.txt");
  EXPECT_FALSE(kitti.has_stamps());
  expect_same_poses(kitti, 1e-15);  // through the rotation matrix
  write_tartanair_trajectory(dir / "pose_left.txt", t);
  EXPECT_EQ(detect_trajectory_format(dir / "pose_left.txt"), TrajectoryFormat::kTartanair);
  expect_same_poses(read_trajectory(dir / "pose_left.txt"), 1e-12);
  // NED order (t_z, t_x, t_y, q_z, q_x, q_y, q_w) with 12 decimals in the exponent form, as fslam synth writes.
  EXPECT_EQ(read_lines(dir / "pose_left.txt")[1],
            "3.000000000000e+00 1.000000000000e+00 2.000000000000e+00 5.000000000000e-01 5.000000000000e-01 "
            "-5.000000000000e-01 5.000000000000e-01");
  for (const TrajectoryFormat format : {TrajectoryFormat::kTum, TrajectoryFormat::kEuroc}) {
    const auto path = dir / ("by_name." + to_string(format));
    write_trajectory(path, t, format);
    EXPECT_EQ(read_trajectory(path, {format}).positions, t.positions) << to_string(format);
  }
  expect_error([&] { write_trajectory(dir / "auto.txt", t, TrajectoryFormat::kAuto); },
               {"auto.txt", "name the format"});
  Trajectory unstamped = kitti;
  expect_error([&] { write_tum_trajectory(dir / "no_stamps.txt", unstamped); }, {"no_stamps.txt", "stamp"});
  expect_error([&] { write_euroc_trajectory(dir / "no_stamps.csv", unstamped); }, {"no_stamps.csv", "stamp"});
}

}  // namespace
}  // namespace fslam::base
