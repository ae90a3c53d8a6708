#include "fslam/eval/association.h"

#include <gtest/gtest.h>

#include "base_test_support.h"
#include "fslam/base/trajectory_io.h"
#include "fslam/util/check.h"

namespace fslam::eval {
namespace {

using base::testing::trajectories_dir;
using Indices = std::vector<std::size_t>;

TEST(AssociateEvo, NearestNeighbourFromTheShorterTrajectoryManyToOne) {
  // The estimate (3 stamps) is shorter: each of its stamps takes the nearest reference stamp within 0.01 s.
  const std::vector<double> ref = {0.0, 0.1, 0.2, 0.3, 0.4};
  const std::vector<double> est = {0.104, 0.108, 0.35};
  const Association a = associate_evo(ref, est, 0.01);
  EXPECT_EQ(a.est_indices, (Indices{0, 1}));
  EXPECT_EQ(a.ref_indices, (Indices{1, 1}));  // many-to-one: both land on 0.1; 0.35 is 0.05 from anything
}

TEST(AssociateEvo, ReferenceShorterAndBoundaryInclusive) {
  const std::vector<double> ref = {1.0, 2.0};
  const std::vector<double> est = {0.5, 0.9921875, 1.5, 2.0078125, 3.0};  // exact binary fractions
  const Association a = associate_evo(ref, est, 0.0078125);               // |Δt| <= max_diff is accepted
  EXPECT_EQ(a.ref_indices, (Indices{0, 1}));
  EXPECT_EQ(a.est_indices, (Indices{1, 3}));
  EXPECT_THROW(associate_evo(ref, est, 0.0078), Error);  // just below: nothing matches
}

TEST(AssociateEvo, TiesGoToTheEarlierStampAndOffsetShiftsTheEstimate) {
  const std::vector<double> ref = {0.0, 0.25, 0.5, 0.75, 1.0};
  const std::vector<double> est = {0.125, 0.5};
  // 0.125 is exactly between 0.0 and 0.25.
  const Association tie = associate_evo(ref, est, 0.125);
  EXPECT_EQ(tie.ref_indices, (Indices{0, 2}));
  // Offset +0.25 moves the estimate's stamps to 0.375 and 0.75.
  const Association shifted = associate_evo(ref, est, 0.125, 0.25);
  EXPECT_EQ(shifted.ref_indices, (Indices{1, 3}));
}

TEST(AssociateEvo, UnsortedStampsUseTheLinearSearch) {
  const std::vector<double> ref = {0.3, 0.0, 0.2, 0.1};
  const std::vector<double> est = {0.101, 0.299};
  const Association a = associate_evo(ref, est, 0.01);
  EXPECT_EQ(a.ref_indices, (Indices{3, 0}));
  EXPECT_EQ(a.est_indices, (Indices{0, 1}));
}

TEST(AssociateEvo, NoMatchIsAClearError) {
  try {
    associate_evo({0.0, 1.0, 2.0}, {10.0, 11.0, 12.0}, 0.01);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no matching time stamps"), std::string::npos);
  }
  EXPECT_THROW(associate_evo({}, {1.0}, 0.01), Error);
}

TEST(AssociateTum, GreedyOneToOneByIncreasingTimeDifferenceStrict) {
  const std::vector<double> ref = {0.0, 0.1, 0.2};
  const std::vector<double> est = {0.105, 0.109, 0.3};
  // 0.105 ↔ 0.1 (|Δt| 0.005) first; 0.109 cannot reuse 0.1; 0.109 ↔ 0.2 is 0.091 > 0.02. 0.3: none.
  const Association a = associate_tum(ref, est, 0.02);
  EXPECT_EQ(a.ref_indices, (Indices{1}));
  EXPECT_EQ(a.est_indices, (Indices{0}));
  // Strict inequality: a difference of exactly max_diff is rejected.
  EXPECT_THROW(associate_tum({0.0}, {0.5}, 0.5), Error);
  EXPECT_EQ(associate_tum({0.0}, {0.5}, 0.5000001).size(), 1u);
}

TEST(AssociateTum, RepeatedStampsKeepTheLastPose) {
  const Association a = associate_tum({0.0, 1.0}, {0.0, 1.0, 1.0}, 0.02);
  EXPECT_EQ(a.ref_indices, (Indices{0, 1}));
  EXPECT_EQ(a.est_indices, (Indices{0, 2}));
}

TEST(AssociateIndex, NeedsEqualSizes) {
  EXPECT_EQ(associate_by_index(3, 3).size(), 3u);
  EXPECT_THROW(associate_by_index(3, 4), Error);
}

// Pair counts of ../shared/data/README.md.
TEST(AssociationReference, PairCountsOfTheStandardTools) {
  const auto dir = trajectories_dir();
  const base::Trajectory fr1_gt = base::read_trajectory(dir / "freiburg1_xyz-groundtruth.txt");
  const base::Trajectory fr1_orb = base::read_trajectory(dir / "freiburg1_xyz-ORB_kf_mono.txt");
  const base::Trajectory fr1_rgbd = base::read_trajectory(dir / "freiburg1_xyz-rgbdslam.txt");
  const base::Trajectory fr2_gt = base::read_trajectory(dir / "fr2_desk_groundtruth.txt");
  const base::Trajectory fr2_orb = base::read_trajectory(dir / "fr2_desk_ORB.txt");
  EXPECT_EQ(associate_evo(fr1_gt.stamps, fr1_orb.stamps).size(), 32u);
  EXPECT_EQ(associate_evo(fr2_gt.stamps, fr2_orb.stamps).size(), 2174u);
  EXPECT_EQ(associate_evo(fr1_gt.stamps, fr1_rgbd.stamps).size(), 785u);
  // The TUM associate.py rule (one-to-one, |Δt| < 0.02).
  EXPECT_EQ(associate_tum(fr2_gt.stamps, fr2_orb.stamps).size(), 2223u);
  EXPECT_EQ(associate_tum(fr1_gt.stamps, fr1_rgbd.stamps).size(), 786u);
}

}  // namespace
}  // namespace fslam::eval
