#include "fslam/eval/trajectory_metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "base_test_support.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

using base::testing::trajectories_dir;

// The README's numbers are printed with 9 decimals (6 for the statistics): ours agree to half a unit of the last
// digit (5e-10), far inside the required 1e-6; 1e-9 is checked.
constexpr double kTol9 = 1e-9;

struct Reference {
  const char* ref;
  const char* est;
  std::size_t pairs;
  double se3_rmse, sim3_rmse, sim3_scale;
};

TEST(AteReference, MatchesTheNumbersOfEvoApe) {
  const Reference cases[] = {
      {"freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-ORB_kf_mono.txt", 32, 0.024301632, 0.009754582, 1.105622364},
      {"fr2_desk_groundtruth.txt", "fr2_desk_ORB.txt", 2174, 0.008118978, 0.006123163, 0.996969831},
      {"freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", 785, 0.013470089, 0.013389385, 1.008001390},
      {"KITTI_00_gt.txt", "KITTI_00_ORB.txt", 4541, 1.303449715, 0.937709074, 1.004698076},
  };
  for (const Reference& c : cases) {
    SCOPED_TRACE(c.est);
    const base::Trajectory ref = base::read_trajectory(trajectories_dir() / c.ref);
    const base::Trajectory est = base::read_trajectory(trajectories_dir() / c.est);
    TrajectoryEvalOptions options;
    options.alignment = Alignment::kSE3;
    const AteResult se3 = compute_ate(ref, est, options);
    options.alignment = Alignment::kSim3;
    const AteResult sim3 = compute_ate(ref, est, options);
    EXPECT_EQ(se3.pairs.size(), c.pairs);
    EXPECT_EQ(sim3.pairs.size(), c.pairs);
    EXPECT_NEAR(se3.stats.rmse, c.se3_rmse, kTol9);
    EXPECT_NEAR(sim3.stats.rmse, c.sim3_rmse, kTol9);
    EXPECT_NEAR(sim3.transform.scale, c.sim3_scale, kTol9);
    EXPECT_EQ(se3.transform.scale, 1.0);
  }
}

TEST(AteReference, StatisticsOfFr1XyzOrbKeyframesSim3) {
  const base::Trajectory ref = base::read_trajectory(trajectories_dir() / "freiburg1_xyz-groundtruth.txt");
  const base::Trajectory est = base::read_trajectory(trajectories_dir() / "freiburg1_xyz-ORB_kf_mono.txt");
  const AteResult r = compute_ate(ref, est);  // defaults: evo association, Sim(3)
  EXPECT_NEAR(r.stats.mean, 0.008219, 5e-7);
  EXPECT_NEAR(r.stats.median, 0.007909, 5e-7);
  EXPECT_NEAR(r.stats.std, 0.005254, 5e-7);
  EXPECT_NEAR(r.stats.min, 0.001877, 5e-7);
  EXPECT_NEAR(r.stats.max, 0.027924, 5e-7);
  EXPECT_NEAR(r.stats.rmse, 0.009754582, 5e-10);
  // sse = n · rmse², rmse² = mean² + std² (population std).
  EXPECT_NEAR(r.stats.sse, 32 * r.stats.rmse * r.stats.rmse, 1e-15);
  EXPECT_NEAR(r.stats.rmse * r.stats.rmse, r.stats.mean * r.stats.mean + r.stats.std * r.stats.std, 1e-15);
}

TEST(AteReference, TumRulePairCountsThroughComputeAte) {
  TrajectoryEvalOptions options;
  options.association = AssociationRule::kTum;
  const AteResult fr2 = compute_ate(base::read_trajectory(trajectories_dir() / "fr2_desk_groundtruth.txt"),
                                    base::read_trajectory(trajectories_dir() / "fr2_desk_ORB.txt"), options);
  EXPECT_EQ(fr2.pairs.size(), 2223u);
  const AteResult fr1 = compute_ate(base::read_trajectory(trajectories_dir() / "freiburg1_xyz-groundtruth.txt"),
                                    base::read_trajectory(trajectories_dir() / "freiburg1_xyz-rgbdslam.txt"), options);
  EXPECT_EQ(fr1.pairs.size(), 786u);
}

TEST(Statistics, NumpySemantics) {
  const ErrorStatistics s = compute_statistics({3.0, 1.0, 4.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);           // mean of the two middle values
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // ddof 0
  EXPECT_DOUBLE_EQ(s.sse, 30.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(compute_statistics({5.0, 1.0, 2.0}).median, 2.0);
  EXPECT_THROW(compute_statistics({}), Error);
}

// A synthetic pair: est = S⁻¹(ref) with a known similarity S, plus a known offset on every other pose.
struct Synthetic {
  base::Trajectory ref, est;
  Similarity3 truth;
};

Synthetic make_synthetic(int n, std::mt19937& rng) {
  Synthetic s;
  std::normal_distribution<double> g;
  s.truth.rotation = Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2).normalized().toRotationMatrix();
  s.truth.translation = Eigen::Vector3d(1.0, -2.0, 0.5);
  s.truth.scale = 2.0;
  const Eigen::Quaterniond rot(s.truth.rotation);
  for (int i = 0; i < n; ++i) {
    const double t = 0.1 * i;
    const Eigen::Vector3d p(std::sin(t), std::cos(0.7 * t), 0.3 * t);
    const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * t, Eigen::Vector3d::UnitZ()) *
                                                    Eigen::AngleAxisd(0.1 * t, Eigen::Vector3d::UnitX()));
    s.ref.push_back(t, p, q);
    const Eigen::Vector3d p_est = s.truth.rotation.transpose() * (p - s.truth.translation) / s.truth.scale;
    s.est.push_back(t + 0.001 * g(rng), p_est, rot.conjugate() * q);
  }
  return s;
}

TEST(Ate, SyntheticSimilarityGivesZeroErrorAndTheInverseTransform) {
  std::mt19937 rng(2);
  const Synthetic s = make_synthetic(50, rng);
  const AteResult sim3 = compute_ate(s.ref, s.est);
  EXPECT_EQ(sim3.pairs.size(), 50u);
  EXPECT_NEAR(sim3.stats.max, 0.0, 1e-12);
  EXPECT_NEAR(sim3.transform.scale, 2.0, 1e-12);
  EXPECT_NEAR((sim3.transform.rotation - s.truth.rotation).norm(), 0.0, 1e-12);
  // Aligned orientations match the reference too.
  for (std::size_t i = 0; i < sim3.est.size(); ++i)
    EXPECT_NEAR(sim3.est.orientations[i].angularDistance(sim3.ref.orientations[i]), 0.0, 1e-9);
  // Without alignment the error is the distance between the two frames' positions.
  TrajectoryEvalOptions none;
  none.alignment = Alignment::kNone;
  const AteResult raw = compute_ate(s.ref, s.est, none);
  EXPECT_NEAR(raw.errors[3], (s.ref.positions[3] - s.est.positions[3]).norm(), 1e-15);
}

TEST(Ate, ErrorsWithoutCommonStampsOrWithTooFewPairs) {
  std::mt19937 rng(4);
  Synthetic s = make_synthetic(10, rng);
  base::Trajectory late = s.est;
  for (double& t : late.stamps) t += 100.0;
  EXPECT_THROW(compute_ate(s.ref, late), Error);
  const base::Trajectory two = s.est.subset({0, 1});
  EXPECT_THROW(compute_ate(s.ref, two), Error);  // 2 pairs cannot be aligned
  TrajectoryEvalOptions none;
  none.alignment = Alignment::kNone;
  EXPECT_EQ(compute_ate(s.ref, two, none).pairs.size(), 2u);  // but can be compared unaligned
}

TEST(Rpe, KnownRelativeErrors) {
  // Reference: unit steps along x. Estimate: every step is 1.1 long and turned 1° about z more than the reference.
  base::Trajectory ref, est;
  Eigen::Isometry3d p_est = Eigen::Isometry3d::Identity();
  const double step_angle = M_PI / 180.0;
  for (int i = 0; i < 6; ++i) {
    ref.push_back(i, Eigen::Vector3d(i, 0, 0), Eigen::Quaterniond::Identity());
    est.push_back(i, p_est.translation(), Eigen::Quaterniond(p_est.rotation()));
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.translation() = Eigen::Vector3d(1.1, 0, 0);
    step.linear() = Eigen::AngleAxisd(step_angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p_est = p_est * step;
  }
  const RpeResult r = compute_rpe(ref, est);
  ASSERT_EQ(r.pairs.size(), 5u);
  // E = (Q_rel)⁻¹ P_rel = [Rz(1°) | (0.1, 0, 0)]: 0.1 m and 1° for every pair.
  EXPECT_NEAR(r.translation.max, 0.1, 1e-12);
  EXPECT_NEAR(r.translation.min, 0.1, 1e-12);
  EXPECT_NEAR(r.rotation_deg.mean, 1.0, 1e-9);
  RpeOptions two;
  two.delta = 2;
  const RpeResult r2 = compute_rpe(ref, est, two);
  EXPECT_EQ(r2.pairs.size(), 2u);  // (0, 2), (2, 4)
  EXPECT_NEAR(r2.rotation_deg.max, 2.0, 1e-9);
  two.all_pairs = true;
  EXPECT_EQ(compute_rpe(ref, est, two).pairs.size(), 4u);
  RpeOptions metres;
  metres.delta = 2.0;
  metres.unit = DeltaUnit::kMeters;
  EXPECT_EQ(compute_rpe(ref, est, metres).pairs.size(), 2u);  // path of the estimate: 1.1 per step
  RpeOptions degrees;
  degrees.delta = 1.5;
  degrees.unit = DeltaUnit::kDegrees;
  EXPECT_EQ(compute_rpe(ref, est, degrees).pairs.size(), 2u);
  RpeOptions bad;
  bad.delta = 1.5;
  EXPECT_THROW(compute_rpe(ref, est, bad), Error);
  bad.delta = 100;
  EXPECT_THROW(compute_rpe(ref, est, bad), Error);
}

TEST(Report, PrintsPairsScaleAndStatisticsWithTenSignificantDigits) {
  const base::Trajectory ref = base::read_trajectory(trajectories_dir() / "freiburg1_xyz-groundtruth.txt");
  const base::Trajectory est = base::read_trajectory(trajectories_dir() / "freiburg1_xyz-ORB_kf_mono.txt");
  const AteResult r = compute_ate(ref, est);
  const std::string text = format_ate_report(r);
  EXPECT_NE(text.find("\npairs 32\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nscale 1.10562236"), std::string::npos) << text;
  EXPECT_NE(text.find("\nrmse 0.00975458"), std::string::npos) << text;
  for (const char* name : {"mean", "median", "std", "min", "max", "sse"})
    EXPECT_NE(text.find(std::string("\n") + name + " "), std::string::npos) << name;
  // 12 significant digits of the rmse.
  std::ostringstream rmse;
  rmse << std::setprecision(12) << r.stats.rmse;
  EXPECT_NE(text.find("rmse " + rmse.str() + "\n"), std::string::npos);
  EXPECT_GE(rmse.str().size(), 13u);
  const std::string json = format_ate_json(r);
  EXPECT_NE(json.find("\"pairs\": 32"), std::string::npos) << json;
  EXPECT_NE(json.find("\"rmse\": 0.00975458"), std::string::npos) << json;
}

}  // namespace
}  // namespace fslam::eval
