// Sequence readers on the real files in ../shared/data/sequences and on small layouts written by the tests.
#include "fslam/data/readers.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "fslam/geom/se3.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::data {
namespace {

namespace fs = std::filesystem;

fs::path sequences_dir() {
  return testing::shared_data_dir() / "sequences";
}

// Expects `f` to throw fslam::Error whose message contains every fragment.
template <typename F>
void expect_error(F&& f, std::initializer_list<std::string> fragments) {
  try {
    f();
    ADD_FAILURE() << "no fslam::Error thrown";
  } catch (const Error& error) {
    const std::string what = error.what();
    for (const std::string& fragment : fragments) EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

Eigen::Isometry3d to_isometry(const at::Tensor& pose) {
  const at::Tensor p = pose.to(at::kDouble).contiguous();
  const double* v = p.data_ptr<double>();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(v[6], v[3], v[4], v[5]).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return t;
}

std::vector<double> as_vector(const at::Tensor& t) {
  const at::Tensor c = t.to(at::kDouble).contiguous();
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}

TEST(EurocReader, MicroSequenceHas95FramesWithNanosecondStamps) {
  const fs::path root = sequences_dir() / "euroc_V1_01_micro";
  if (!fs::exists(root)) GTEST_SKIP() << "no shared data at " << root;
  auto seq = open_sequence(root);
  ASSERT_EQ(seq->size(), 95);
  EXPECT_EQ(seq->name(), "euroc/euroc_V1_01_micro");
  // Stamps: data.csv's nanoseconds, read independently here.
  std::ifstream csv(root / "mav0/cam0/data.csv");
  std::string line;
  std::vector<long long> ns;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    ns.push_back(std::stoll(line.substr(0, line.find(','))));
  }
  ASSERT_EQ(ns.size(), 95u);
  for (int64_t i : {0, 1, 47, 94}) {
    const Frame f = seq->read(i);
    EXPECT_NEAR(f.timestamp, static_cast<double>(ns[i]) * 1e-9, 1e-6);
    EXPECT_EQ(f.image.sizes(), at::IntArrayRef({3, 480, 752}));
    EXPECT_EQ(f.image.scalar_type(), at::kByte);
    EXPECT_TRUE(at::equal(f.image[0], f.image[1]) && at::equal(f.image[1], f.image[2]));  // gray → RGB
    // Undistorted to the same pinhole camera (752 and 480 are multiples of 8: no crop).
    EXPECT_EQ(as_vector(f.intrinsics), (std::vector<double>{458.654, 457.296, 367.215, 248.375}));
    EXPECT_FALSE(f.cam_from_world.has_value());  // the micro copy has no state_groundtruth_estimate0/data.csv
  }
  EXPECT_NEAR(seq->read(1).timestamp - seq->read(0).timestamp, 0.05, 1e-6);  // 20 Hz
  // Undistortion changes the image: the raw PNG differs from the output, mostly near the borders.
  const cv::Mat raw =
      cv::imread((root / "mav0/cam0/data" / (std::to_string(ns[0]) + ".png")).string(), cv::IMREAD_GRAYSCALE);
  const at::Tensor raw_t = at::from_blob(raw.data, {480, 752}, at::kByte).to(at::kFloat);
  const at::Tensor out = seq->read(0).image[0].to(at::kFloat);
  EXPECT_GT((raw_t - out).abs().mean().item<double>(), 2.0);

  ReaderOptions strided;
  strided.stride = 3;
  strided.start = 1;
  strided.height = 384;
  strided.width = 512;
  auto sub = open_euroc(root, strided);
  ASSERT_EQ(sub->size(), 32);  // 1, 4, ..., 94
  const Frame f = sub->read(31);
  EXPECT_EQ(f.source_index, 94);
  EXPECT_NEAR(f.timestamp, static_cast<double>(ns[94]) * 1e-9, 1e-6);
  EXPECT_EQ(f.image.sizes(), at::IntArrayRef({3, 384, 512}));
}

// Radial-tangential distortion of normalised coordinates, written out here (independent of OpenCV).
Eigen::Vector2d radtan(const Eigen::Vector2d& p, const std::array<double, 4>& d) {
  const double x = p.x(), y = p.y(), r2 = x * x + y * y;
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2;
  return {x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x),
          y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y};
}

// Centroid of the bright pixels of channel 0.
Eigen::Vector2d bright_centroid(const at::Tensor& image) {
  const at::Tensor w = (image[0].to(at::kDouble) - 128).clamp_min(0);
  const at::Tensor ys = at::arange(image.size(1), at::kDouble).view({-1, 1});
  const at::Tensor xs = at::arange(image.size(2), at::kDouble).view({1, -1});
  const double total = w.sum().item<double>();
  return {(w * xs).sum().item<double>() / total, (w * ys).sum().item<double>() / total};
}

TEST(EurocReader, UndistortionAndResizePutAPointWhereThePinholeIntrinsicsProjectIt) {
  const fs::path root = testing::make_temp_dir("euroc_blob");
  fs::create_directories(root / "mav0/cam0/data");
  const std::array<double, 4> k{458.654, 457.296, 367.215, 248.375};
  const std::array<double, 4> d{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  std::ofstream(root / "mav0/cam0/sensor.yaml")
      << "%YAML:1.0\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,\n"
         "         0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]\nresolution: [752, 480]\ncamera_model: pinhole\n"
         "intrinsics: [458.654, 457.296, 367.215, 248.375]\ndistortion_model: radial-tangential\n"
         "distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n";
  // Normalised image points near a corner (strong distortion) and the centre.
  const std::vector<Eigen::Vector2d> points{{-0.6, -0.4}, {0.55, 0.35}, {0.05, -0.02}};
  std::ofstream csv(root / "mav0/cam0/data.csv");
  csv << "#timestamp [ns],filename\n";
  for (size_t i = 0; i < points.size(); ++i) {
    const long long ns = 1000000000LL + static_cast<long long>(i) * 50000000LL;
    csv << ns << "," << ns << ".png\n";
    cv::Mat raw(480, 752, CV_8UC1, cv::Scalar(0));
    const Eigen::Vector2d dist = radtan(points[i], d);
    cv::circle(raw, cv::Point2d(k[0] * dist.x() + k[2], k[1] * dist.y() + k[3]) * 16, 3 * 16, cv::Scalar(255),
               cv::FILLED, cv::LINE_AA, 4);
    cv::imwrite((root / "mav0/cam0/data" / (std::to_string(ns) + ".png")).string(), raw);
  }
  csv.close();
  // test_euroc.py's rectified camera P_l and rotation R_l (configs/slam/euroc.yaml).
  const std::array<double, 4> p_l{435.2046959714599, 435.2046959714599, 367.4517211914062, 252.2008514404297};
  const std::array<double, 9> r_l{0.999966347530033,     -0.001422739138722922, 0.008079580483432283,
                                  0.001365741834644127,  0.9999741760894847,    0.007055629199258132,
                                  -0.008089410156878961, -0.007044357138835809, 0.9999424675829176};
  std::vector<ReaderOptions> cases(5);
  cases[1].height = 384, cases[1].width = 512;
  cases[2].height = 240, cases[2].width = 320;
  cases[3].height = 320, cases[3].width = 512, cases[3].resize = ResizeMode::kStretch;
  cases[3].undistort_to = p_l, cases[3].rectification = r_l;
  cases[4].height = 240, cases[4].width = 320, cases[4].resize = ResizeMode::kStretch;
  cases[4].crop_y = 8, cases[4].crop_x = 16, cases[4].undistort_to = p_l;
  for (const ReaderOptions& options : cases) {
    const int64_t h = options.height, w = options.width;
    auto seq = open_euroc(root, options);
    ASSERT_EQ(seq->size(), 3);
    ASSERT_EQ(seq->height(), h == 0 ? 480 : h);
    ASSERT_EQ(seq->width(), w == 0 ? 752 : w);
    for (size_t i = 0; i < points.size(); ++i) {
      const Frame f = seq->read(static_cast<int64_t>(i));
      const auto kk = as_vector(f.intrinsics);
      if (options.undistort_to) {  // P_l stretched to the size plus its borders, then the border crop
        const double sx = (w + 2.0 * options.crop_x) / 752.0, sy = (h + 2.0 * options.crop_y) / 480.0;
        EXPECT_NEAR(kk[0], p_l[0] * sx, 1e-9);
        EXPECT_NEAR(kk[1], p_l[1] * sy, 1e-9);
        EXPECT_NEAR(kk[2], (p_l[2] + 0.5) * sx - 0.5 - options.crop_x, 1e-9);
        EXPECT_NEAR(kk[3], (p_l[3] + 0.5) * sy - 0.5 - options.crop_y, 1e-9);
      }
      Eigen::Vector3d ray(points[i].x(), points[i].y(), 1.0);
      if (options.rectification) {
        ray = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(options.rectification->data()) * ray;
      }
      const Eigen::Vector2d expected(kk[0] * ray.x() / ray.z() + kk[2], kk[1] * ray.y() / ray.z() + kk[3]);
      const Eigen::Vector2d found = bright_centroid(f.image);
      // The disc has a 3 px radius: its centroid is located to a fraction of a pixel; 0.35 px is far below the
      // ~10 px the distortion moves the corner points.
      EXPECT_LT((found - expected).norm(), 0.35) << "size " << h << "x" << w << " point " << i << " found "
                                                 << found.transpose() << " expected " << expected.transpose();
    }
  }
  fs::remove_all(root);
}

TEST(EurocReader, GroundTruthIsConvertedFromBodyToCam0WithTBS) {
  const fs::path real = sequences_dir() / "euroc_V1_01_micro";
  if (!fs::exists(real)) GTEST_SKIP() << "no shared data";
  // The real cam0 calibration (its T_BS) and two real images, with a body ground truth written here.
  const fs::path root = testing::make_temp_dir("euroc_gt");
  fs::create_directories(root / "mav0/cam0/data");
  fs::create_directories(root / "mav0/state_groundtruth_estimate0");
  fs::copy_file(real / "mav0/cam0/sensor.yaml", root / "mav0/cam0/sensor.yaml");
  std::ofstream csv(root / "mav0/cam0/data.csv");
  csv << "#timestamp [ns],filename\n";
  const std::vector<std::string> stamps{"1403715273262142976", "1403715273312143104"};
  for (const std::string& ns : stamps) {
    csv << ns << "," << ns << ".png\n";
    fs::copy_file(real / "mav0/cam0/data" / (ns + ".png"), root / "mav0/cam0/data" / (ns + ".png"));
  }
  csv.close();
  // Body pose: rotation 30° about (1, 2, 3)/|·|, position (1, 2, 3); rows at both stamps + 1 ms; w x y z order.
  const Eigen::Quaterniond q_wb(Eigen::AngleAxisd(0.5236, Eigen::Vector3d(1, 2, 3).normalized()));
  std::ofstream gt(root / "mav0/state_groundtruth_estimate0/data.csv");
  gt << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], v...\n";
  gt.precision(17);
  for (const std::string& ns : stamps) {
    gt << std::stoll(ns) + 1000000 << ",1,2,3," << q_wb.w() << "," << q_wb.x() << "," << q_wb.y() << "," << q_wb.z()
       << ",0,0,0,0,0,0,0,0,0\n";
  }
  gt.close();
  auto seq = open_euroc(root);
  ASSERT_EQ(seq->size(), 2);
  const Frame f = seq->read(1);
  ASSERT_TRUE(f.cam_from_world.has_value());
  // T_WC = T_WB · T_BS with T_BS from sensor.yaml (row-major 4×4), written out here.
  Eigen::Matrix4d t_bs;
  t_bs << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949, 0, 0, 0, 1;
  Eigen::Matrix4d t_wb = Eigen::Matrix4d::Identity();
  t_wb.topLeftCorner<3, 3>() = q_wb.toRotationMatrix();
  t_wb.topRightCorner<3, 1>() = Eigen::Vector3d(1, 2, 3);
  const Eigen::Matrix4d expected_cam_from_world = (t_wb * t_bs).inverse();
  const Eigen::Matrix4d got = to_isometry(*f.cam_from_world).matrix();
  EXPECT_LT((got - expected_cam_from_world).cwiseAbs().maxCoeff(), 1e-6) << got << "\n" << expected_cam_from_world;
  // A ground-truth stamp 1 ms away is within max_time_diff; with 0.5 ms it is not.
  ReaderOptions strict;
  strict.max_time_diff = 0.0005;
  EXPECT_FALSE(open_euroc(root, strict)->read(0).cam_from_world.has_value());
  fs::remove_all(root);
}

TEST(TumReader, CabinetKeyframesHave58PosesFromTheTabSeparatedFile) {
  const fs::path root = sequences_dir() / "tum_fr3_cabinet_58kf";
  if (!fs::exists(root)) GTEST_SKIP() << "no shared data at " << root;
  auto seq = open_sequence(root);
  ASSERT_EQ(seq->size(), 58);
  EXPECT_EQ(seq->intrinsics(), (std::array<double, 4>{535.4, 539.2, 320.1, 247.6}));  // from TUM3.yaml
  double path_length = 0;
  Eigen::Vector3d last_centre;
  for (int64_t i = 0; i < seq->size(); ++i) {
    const Frame f = seq->read(i);
    ASSERT_TRUE(f.cam_from_world.has_value()) << i;
    const Eigen::Vector3d centre = to_isometry(*f.cam_from_world).inverse().translation();
    if (i > 0) path_length += (centre - last_centre).norm();
    last_centre = centre;
    if (i == 0) {
      EXPECT_NEAR(f.timestamp, 1341841278.8427, 1e-6);
      // File row 0 is camera→world: t = (−2.5508, 0.9872, 1.1019).
      EXPECT_LT((centre - Eigen::Vector3d(-2.5508, 0.9872, 1.1019)).norm(), 1e-9);
      const auto q = as_vector(f.cam_from_world->slice(0, 3));
      // q(cam_from_world) = conj(q(world_from_cam)) = (0.4871, −0.7673, 0.3519, 0.2239)/|·|
      const double n = std::sqrt(0.4871 * 0.4871 + 0.7673 * 0.7673 + 0.3519 * 0.3519 + 0.2239 * 0.2239);
      EXPECT_NEAR(q[0], 0.4871 / n, 1e-9);
      EXPECT_NEAR(q[1], -0.7673 / n, 1e-9);
      EXPECT_NEAR(q[3], 0.2239 / n, 1e-9);
      ReaderOptions options;
      options.load_depth = true;
      options.max_frames = 1;
      const Frame fd = open_tum(root, options)->read(0);
      ASSERT_TRUE(fd.depth.has_value());
      EXPECT_FALSE(f.depth.has_value());
      const at::Tensor& depth = *fd.depth;
      EXPECT_EQ(depth.sizes(), at::IntArrayRef({480, 640}));
      const at::Tensor valid = depth > 0;
      EXPECT_GT(valid.to(at::kFloat).mean().item<double>(), 0.5);
      const double mean_depth = depth.masked_select(valid).mean().item<double>();
      EXPECT_GT(mean_depth, 0.5);
      EXPECT_LT(mean_depth, 5.0);
    }
  }
  EXPECT_NEAR(path_length, 8.3, 0.3);  // the README: 8.3 m, ~14 cm between keyframes
}

TEST(TumReader, ListsAssociateByNearestStamp) {
  // fr1/xyz's real rgb.txt and depth.txt (no images): the reader associates depth within 0.02 s.
  const fs::path lists = sequences_dir() / "tum_fr1_xyz_lists";
  if (!fs::exists(lists)) GTEST_SKIP() << "no shared data";
  const fs::path root = testing::make_temp_dir("tum_lists") / "rgbd_dataset_freiburg1_xyz";
  fs::create_directories(root / "rgb");
  fs::copy_file(lists / "rgb.txt", root / "rgb.txt");
  fs::copy_file(lists / "depth.txt", root / "depth.txt");
  // Only the first image exists: the camera size comes from it, and the fr1 calibration from the folder name.
  std::ifstream in(root / "rgb.txt");
  std::string line, first;
  while (std::getline(in, line)) {
    if (line[0] == '#' || line.rfind("timestamp", 0) == 0) continue;
    first = line.substr(line.find(' ') + 1);
    break;
  }
  cv::imwrite((root / first).string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 20, 30)));
  // groundtruth.txt with rows exactly at the first two image stamps + 0.003 s, and one 0.5 s away.
  std::ofstream(root / "groundtruth.txt") << "# ground truth\n1305031102.178304 1 2 3 0 0 0 1\n"
                                          << "1305031102.214214 1 2 3.5 0 0 0 1\n1305031103.5 0 0 0 0 0 0 1\n";
  auto seq = open_tum(root);
  EXPECT_EQ(seq->size(), 798);  // fr1/xyz has 798 rgb images
  EXPECT_EQ(seq->intrinsics()[0], 517.3);
  const Frame f = seq->read(0);
  EXPECT_NEAR(f.timestamp, 1305031102.175304, 1e-6);
  ASSERT_TRUE(f.cam_from_world.has_value());
  EXPECT_EQ(as_vector(*f.cam_from_world), (std::vector<double>{-1, -2, -3, -0., -0., -0., 1}));
  expect_error([&] { seq->read(1); }, {"rgb/1305031102.211214.png", "missing"});
  // Depth 1305031102.160407 is 0.015 s from image 0 (associated), but the file does not exist.
  ReaderOptions with_depth;
  with_depth.load_depth = true;
  auto depth_seq = open_tum(root, with_depth);
  expect_error([&] { depth_seq->read(0); }, {"depth/1305031102.160407.png", "depth file missing"});
  with_depth.max_time_diff = 0.01;  // now no depth is close enough: the frame comes without depth
  EXPECT_FALSE(open_tum(root, with_depth)->read(0).depth.has_value());
  fs::remove_all(root.parent_path());
}

// Bilinear sample of a [H, W] float depth map at (x, y); 0 when any of the 4 neighbours is invalid.
double sample_depth(const float* depth, int64_t h, int64_t w, double x, double y) {
  const int64_t x0 = static_cast<int64_t>(std::floor(x)), y0 = static_cast<int64_t>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= w || y0 + 1 >= h) return 0;
  const double ax = x - x0, ay = y - y0;
  const double d00 = depth[y0 * w + x0], d01 = depth[y0 * w + x0 + 1];
  const double d10 = depth[(y0 + 1) * w + x0], d11 = depth[(y0 + 1) * w + x0 + 1];
  if (d00 <= 0 || d01 <= 0 || d10 <= 0 || d11 <= 0) return 0;
  return (1 - ay) * ((1 - ax) * d00 + ax * d01) + ay * ((1 - ax) * d10 + ax * d11);
}

// Distances between frame a's back-projected points and frame b's back-projected surface at the same world point
// (projected into b, depth sampled bilinearly), over a's pixels that land in b; > 10 cm counts as occluded.
struct Agreement {
  double overlap = 0;  // fraction of a's sampled pixels that land in b, unoccluded
  std::vector<double> errors;
};
Agreement world_agreement(const Frame& fa, const Frame& fb, bool swap_pose_direction) {
  const auto k = as_vector(fa.intrinsics);
  Eigen::Isometry3d world_from_a = to_isometry(*fa.cam_from_world).inverse();
  Eigen::Isometry3d world_from_b = to_isometry(*fb.cam_from_world).inverse();
  if (swap_pose_direction) {  // the wrong convention, as a control
    world_from_a = world_from_a.inverse();
    world_from_b = world_from_b.inverse();
  }
  const Eigen::Isometry3d b_from_world = world_from_b.inverse();
  const at::Tensor da = fa.depth->contiguous(), db = fb.depth->contiguous();
  const int64_t h = da.size(0), w = da.size(1);
  Agreement result;
  int64_t tried = 0;
  for (int64_t v = 0; v < h; v += 4) {
    for (int64_t u = 0; u < w; u += 4) {
      const double z = da.data_ptr<float>()[v * w + u];
      if (z <= 0) continue;
      ++tried;
      const Eigen::Vector3d x_world = world_from_a * Eigen::Vector3d((u - k[2]) / k[0] * z, (v - k[3]) / k[1] * z, z);
      const Eigen::Vector3d x_b = b_from_world * x_world;
      if (x_b.z() <= 0.1) continue;
      const double ub = k[0] * x_b.x() / x_b.z() + k[2], vb = k[1] * x_b.y() / x_b.z() + k[3];
      const double zb = sample_depth(db.data_ptr<float>(), h, w, ub, vb);
      if (zb <= 0) continue;
      const Eigen::Vector3d y_world =
          world_from_b * Eigen::Vector3d((ub - k[2]) / k[0] * zb, (vb - k[3]) / k[1] * zb, zb);
      const double error = (y_world - x_world).norm();
      if (error < 0.1) result.errors.push_back(error);
    }
  }
  std::sort(result.errors.begin(), result.errors.end());
  result.overlap = static_cast<double>(result.errors.size()) / std::max<int64_t>(tried, 1);
  return result;
}

TEST(IclNuimReader, BackProjectedPointsOfTwoFramesAgreeInTheWorld) {
  const fs::path root = sequences_dir() / "icl_nuim_5frames";
  if (!fs::exists(root)) GTEST_SKIP() << "no shared data";
  ReaderOptions options;
  options.load_depth = true;
  auto seq = open_sequence(root, options);
  ASSERT_EQ(seq->size(), 5);
  EXPECT_EQ(seq->intrinsics(), (std::array<double, 4>{481.2, -480.0, 319.5, 239.5}));
  // Images 1.png and 3.png (they look at the same wall from 40° apart). Other pairs of this copy agree less well
  // (the 2.png pose is ~4 cm off), so the pair is fixed here.
  const Frame f0 = seq->read(0), f2 = seq->read(2);
  for (const auto& [a, b] : {std::pair{&f0, &f2}, std::pair{&f2, &f0}}) {
    const Agreement good = world_agreement(*a, *b, false);
    ASSERT_GT(good.overlap, 0.2);
    const double median = good.errors[good.errors.size() / 2];
    const double within_2cm =
        static_cast<double>(std::lower_bound(good.errors.begin(), good.errors.end(), 0.02) - good.errors.begin()) /
        good.errors.size();
    EXPECT_LT(median, 0.01);
    EXPECT_GT(within_2cm, 0.85) << "median " << median << " over " << good.errors.size() << " points";
    // Control: the inverse convention does not line the frames up.
    const Agreement bad = world_agreement(*a, *b, true);
    EXPECT_LT(bad.overlap, 0.5 * good.overlap);
  }
}

TEST(SevenScenesReader, PosesAreInvertedCameraToWorldMatrices) {
  const fs::path root = testing::make_temp_dir("7scenes") / "seq-01";
  fs::create_directories(root);
  // camera→world: rotation 90° about z, translation (1, 2, 3).
  for (int i = 0; i < 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame-%06d", i);
    cv::imwrite((root / (std::string(name) + ".color.png")).string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(i)));
    cv::Mat depth(480, 640, CV_16UC1, cv::Scalar(1500));
    depth.at<uint16_t>(0, 0) = 65535;
    cv::imwrite((root / (std::string(name) + ".depth.png")).string(), depth);
    std::ofstream(root / (std::string(name) + ".pose.txt")) << "0 -1 0 1\n1 0 0 2\n0 0 1 " << 3 + i << "\n0 0 0 1\n";
  }
  ReaderOptions options;
  options.load_depth = true;
  auto seq = open_sequence(root, options);
  ASSERT_EQ(seq->size(), 3);
  const Frame f = seq->read(2);
  const Eigen::Isometry3d world_from_cam = to_isometry(*f.cam_from_world).inverse();
  EXPECT_LT((world_from_cam * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(1, 3, 5)).norm(), 1e-12);
  EXPECT_NEAR(f.timestamp, 2.0 / 30.0, 1e-12);
  EXPECT_EQ(f.depth->index({0, 0}).item<float>(), 0.f);  // 65535 = invalid
  EXPECT_FLOAT_EQ(f.depth->index({5, 5}).item<float>(), 1.5f);
  EXPECT_EQ(as_vector(f.intrinsics), (std::vector<double>{585, 585, 320, 240}));
  fs::remove_all(root.parent_path());
}

TEST(ImageFolderAndVideo, ReadFramesWithIntrinsicsAtTheWorkingResolution) {
  const fs::path root = testing::make_temp_dir("folder");
  fs::create_directories(root / "images");
  cv::VideoWriter writer((root / "clip.avi").string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0,
                         cv::Size(320, 240));
  ASSERT_TRUE(writer.isOpened());
  for (int i = 0; i < 6; ++i) {
    cv::Mat bgr(240, 320, CV_8UC3, cv::Scalar(40 * i, 20, 200 - 30 * i));  // B, G, R
    cv::imwrite((root / "images" / ("img_" + std::to_string(i) + ".png")).string(), bgr);
    writer.write(bgr);
  }
  writer.release();
  std::ofstream(root / "calib.txt") << "# fx fy cx cy\n300 310 159.5 119.5\n";
  ReaderOptions options;
  options.height = 120;
  options.width = 160;
  auto folder = open_image_folder(root / "images", root / "calib.txt", options);
  ASSERT_EQ(folder->size(), 6);
  const Frame f = folder->read(3);
  EXPECT_EQ(f.image.sizes(), at::IntArrayRef({3, 120, 160}));
  EXPECT_EQ(f.image[0][10][10].item<uint8_t>(), 200 - 90);  // R
  EXPECT_EQ(f.image[2][10][10].item<uint8_t>(), 120);       // B
  // Halving: fx/2, and the pixel-centre shift (cx + 0.5)/2 − 0.5.
  EXPECT_EQ(as_vector(f.intrinsics), (std::vector<double>{150, 155, 79.5, 59.5}));

  auto video = open_sequence(root / "clip.avi", options, root / "calib.txt");
  ASSERT_EQ(video->size(), 6);
  for (int64_t i : {0, 4, 2, 5}) {  // out of order: backwards reads reopen the file
    const Frame v = video->read(i);
    EXPECT_NEAR(v.timestamp, i / 10.0, 1e-9);
    EXPECT_NEAR(v.image[2].to(at::kFloat).mean().item<double>(), 40.0 * i, 6.0) << i;  // JPEG-compressed blue
  }
  fs::remove_all(root);
}

// test_eth3d.py and demo.py: h1 = int(h0·√(384·512 / (h0·w0))), likewise w1, then [:h1 − h1 % 8, :w1 − w1 % 8].
TEST(ResizeCrop, AreaModeKeepsTheAspectRatioAndCropsTheBottomRightToMultiplesOf8) {
  ReaderOptions options;
  options.height = 384;
  options.width = 512;
  options.resize = ResizeMode::kArea;
  const ResizeCrop eth3d = make_resize_crop(739, 458, options);  // ETH3D SLAM's camera
  const double s = std::sqrt(384.0 * 512.0 / (739.0 * 458.0));
  EXPECT_EQ(eth3d.resized_width, static_cast<int64_t>(739 * s));   // 563
  EXPECT_EQ(eth3d.resized_height, static_cast<int64_t>(458 * s));  // 349
  EXPECT_EQ(std::vector<int64_t>({eth3d.width, eth3d.height, eth3d.x0, eth3d.y0}),
            std::vector<int64_t>({560, 344, 0, 0}));
  EXPECT_DOUBLE_EQ(eth3d.sx, 563.0 / 739.0);
  EXPECT_DOUBLE_EQ(eth3d.sy, 349.0 / 458.0);
  const ResizeCrop vga = make_resize_crop(640, 480, options);
  EXPECT_EQ(std::vector<int64_t>({vga.width, vga.height, vga.x0, vga.y0}), std::vector<int64_t>({512, 384, 0, 0}));

  // TUM (test_tum.py): stretch to 352×256, then 16 columns and 8 rows off each side.
  ReaderOptions tum;
  tum.height = 240;
  tum.width = 320;
  tum.resize = ResizeMode::kStretch;
  tum.crop_y = 8;
  tum.crop_x = 16;
  const ResizeCrop t = make_resize_crop(640, 480, tum);
  EXPECT_EQ(std::vector<int64_t>({t.resized_width, t.resized_height, t.width, t.height, t.x0, t.y0}),
            std::vector<int64_t>({352, 256, 320, 240, 16, 8}));
  const auto k = t.apply({517.3, 516.5, 318.6, 255.3});
  EXPECT_NEAR(k[0], 517.3 * 0.55, 1e-12);
  EXPECT_NEAR(k[2], (318.6 + 0.5) * 0.55 - 0.5 - 16, 1e-12);
  EXPECT_NEAR(k[3], (255.3 + 0.5) * (256.0 / 480.0) - 0.5 - 8, 1e-12);
}

TEST(ReaderErrors, BadResizeAndUndistortionOptionsAreNamed) {
  ReaderOptions o;
  o.height = 240, o.width = 320;
  o.crop_x = -1;
  expect_error([&] { o.check(); }, {"crop"});
  o.crop_x = 16, o.resize = ResizeMode::kArea;
  expect_error([&] { o.check(); }, {"area"});
  o.resize = ResizeMode::kStretch;
  o.rectification = std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 2};
  expect_error([&] { o.check(); }, {"rectification", "rotation"});
  o.rectification.reset();
  o.undistort_to = std::array<double, 4>{0, 400, 320, 240};
  expect_error([&] { o.check(); }, {"undistort_to"});
}

// A TUM-layout sequence in a temp dir with `n` 64×48 images and a calibration.
fs::path make_small_tum(const std::string& tag, int n) {
  const fs::path root = testing::make_temp_dir(tag);
  fs::create_directories(root / "rgb");
  std::ofstream rgb(root / "rgb.txt");
  rgb << "# color images\n";
  for (int i = 0; i < n; ++i) {
    rgb << 100 + i * 0.1 << " rgb/" << i << ".png\n";
    cv::imwrite((root / "rgb" / (std::to_string(i) + ".png")).string(), cv::Mat(48, 64, CV_8UC3, cv::Scalar(i)));
  }
  std::ofstream(root / "calibration.txt") << "50 50 31.5 23.5\n";
  return root;
}

TEST(ReaderErrors, BadInputNamesTheFileAndLine) {
  {  // A missing image.
    const fs::path root = make_small_tum("err_missing", 3);
    fs::remove(root / "rgb/1.png");
    auto seq = open_eth3d(root);
    EXPECT_NO_THROW(seq->read(0));
    expect_error([&] { seq->read(1); }, {(root / "rgb/1.png").string(), "missing"});
    fs::remove_all(root);
  }
  {  // A malformed pose line.
    const fs::path root = make_small_tum("err_pose", 3);
    std::ofstream(root / "groundtruth.txt") << "# header\n100 0 0 0 0 0 0 1\n100.1 0 0 x 0 0 0 1\n";
    expect_error([&] { open_eth3d(root); }, {"groundtruth.txt:3", "field 4", "'x'"});
    std::ofstream(root / "groundtruth.txt") << "100 0 0 0 0 0 0\n";
    expect_error([&] { open_eth3d(root); }, {"groundtruth.txt:1", "expected 8 fields"});
    std::ofstream(root / "groundtruth.txt") << "100 0 0 0 0 0 0 0\n";
    expect_error([&] { open_eth3d(root); }, {"groundtruth.txt:1", "quaternion"});
    fs::remove_all(root);
  }
  {  // An empty sequence.
    const fs::path root = make_small_tum("err_empty", 0);
    expect_error([&] { open_sequence(root); }, {"rgb.txt", "empty sequence"});
    const fs::path empty_dir = testing::make_temp_dir("err_empty_dir");
    expect_error([&] { open_image_folder(empty_dir, empty_dir / "calibration.txt"); }, {"empty sequence"});
    ReaderOptions options;
    options.start = 10;
    const fs::path small = make_small_tum("err_start", 3);
    expect_error([&] { open_eth3d(small, options); }, {"no images left"});
    fs::remove_all(root);
    fs::remove_all(empty_dir);
    fs::remove_all(small);
  }
  {  // An image of the wrong size.
    const fs::path root = make_small_tum("err_size", 3);
    cv::imwrite((root / "rgb/2.png").string(), cv::Mat(40, 64, CV_8UC3, cv::Scalar(0)));
    auto seq = open_eth3d(root);
    expect_error([&] { seq->read(2); }, {(root / "rgb/2.png").string(), "64x40", "64x48"});
    fs::remove_all(root);
  }
  {  // Bad options and a corrupt image.
    ReaderOptions options;
    options.height = 100;
    options.width = 128;
    const fs::path root = make_small_tum("err_options", 2);
    expect_error([&] { open_eth3d(root, options); }, {"multiple of 8"});
    std::ofstream(root / "rgb/0.png") << "not a png";
    expect_error([&] { open_eth3d(root); }, {"rgb/0.png", "cannot decode"});
    cv::imwrite((root / "rgb/0.png").string(), cv::Mat(48, 64, CV_8UC3, cv::Scalar(0)));
    std::ofstream(root / "calibration.txt") << "50 50 31.5\n";
    expect_error([&] { open_eth3d(root); }, {"calibration.txt:1", "expected at least 4"});
    fs::remove_all(root);
  }
}

// Found by tests/fuzz (euroc_sequence, tum_sequence targets): sensor.yaml values that are not numbers, or a
// resolution beyond any camera (cast to int64 unchecked, then the size of the undistortion maps), and ORB-SLAM yaml
// numbers like '-' (std::stod's unnamed std::invalid_argument) are errors naming the file.
TEST(ReaderErrors, BadSensorYamlAndCameraYamlValuesNameTheFile) {
  const fs::path root = testing::make_temp_dir("euroc_bad_yaml");
  fs::create_directories(root / "mav0/cam0");
  std::ofstream(root / "mav0/cam0/data.csv") << "1000000000,1.png\n";
  const std::string t_bs = "T_BS:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n";
  const std::string intrinsics = "intrinsics: [458.6, 457.3, 367.2, 248.4]\n";
  const fs::path yaml = root / "mav0/cam0/sensor.yaml";
  for (const std::string& resolution :
       {"[1e30, 480]", "[.nan, 480]", "[752.5, 480]", "[0, 480]", "[abc, 480]", "[16000, 16000]"}) {
    std::ofstream(yaml) << t_bs << intrinsics << "resolution: " << resolution << "\n";
    expect_error([&] { open_euroc(root); }, {yaml.string(), "resolution"});
  }
  std::ofstream(yaml) << "T_BS: 3\n" << intrinsics << "resolution: [752, 480]\n";
  expect_error([&] { open_euroc(root); }, {yaml.string(), "T_BS"});
  std::ofstream(yaml) << "- a list\n";
  expect_error([&] { open_euroc(root); }, {yaml.string(), "not a YAML map"});
  fs::remove_all(root);

  const fs::path tum = make_small_tum("tum_bad_camera_yaml", 1);
  fs::remove(tum / "calibration.txt");
  std::ofstream(tum / "camera.yaml") << "%YAML:1.0\nCamera.fx: 500\nCamera.fy: -\n";
  expect_error([&] { open_tum(tum); }, {(tum / "camera.yaml").string() + ":3", "Camera.fy", "'-'"});
  fs::remove_all(tum);
}

}  // namespace
}  // namespace fslam::data
