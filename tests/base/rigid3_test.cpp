#include "fslam/base/rigid3.h"

#include <gtest/gtest.h>

#include <string>

#include "fslam/base/fnv1a.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

Rigid3d random_transform(int seed) {
  std::srand(static_cast<unsigned>(seed));
  const Eigen::Vector3d axis = Eigen::Vector3d::Random().normalized();
  return {Eigen::Quaterniond(Eigen::AngleAxisd(3.0 * Eigen::Vector3d::Random().x(), axis)),
          Eigen::Vector3d::Random() * 5.0};
}

// The reference: 4×4 homogeneous matrices.
TEST(Rigid3d, CompositionInverseAndActionMatchHomogeneousMatrices) {
  for (int seed = 1; seed <= 20; ++seed) {
    const Rigid3d c_from_b = random_transform(seed), b_from_a = random_transform(100 + seed);
    const Eigen::Vector3d x_a = Eigen::Vector3d::Random();
    EXPECT_LT(((c_from_b * b_from_a).matrix() - c_from_b.matrix() * b_from_a.matrix()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((b_from_a.inverse().matrix() - b_from_a.matrix().inverse()).cwiseAbs().maxCoeff(), 1e-13);
    const Eigen::Vector4d x_b = b_from_a.matrix() * x_a.homogeneous();
    EXPECT_LT((b_from_a * x_a - x_b.head<3>()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT(((b_from_a * b_from_a.inverse()).matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(Rigid3d, ArrayLayoutIsTranslationThenXyzwQuaternion) {
  const Rigid3d t(Eigen::Quaterniond(0.5, -0.5, 0.5, 0.5), Eigen::Vector3d(1, 2, 3));
  const std::array<double, 7> expected{1, 2, 3, -0.5, 0.5, 0.5, 0.5};
  EXPECT_EQ(t.to_array(), expected);
  const Rigid3d back = Rigid3d::from_array(expected);
  EXPECT_EQ(back.translation, t.translation);
  EXPECT_EQ(back.rotation.coeffs(), t.rotation.coeffs());
  EXPECT_EQ(Rigid3d().matrix(), Eigen::Matrix4d::Identity());
}

TEST(Rigid3d, QuaternionsAndRotationsFromFilesAreCheckedAndNamed) {
  const Eigen::Quaterniond q = checked_quaternion(2, 0, 0, 2, "poses.txt", 7);
  EXPECT_DOUBLE_EQ(q.w(), std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(q.z(), std::sqrt(0.5));
  try {
    checked_quaternion(0, 0, 0, 0, "poses.txt", 7);
    ADD_FAILURE() << "a zero quaternion was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("poses.txt:7: quaternion has zero norm"), std::string::npos) << e.what();
  }
  // Rounded to 6 digits, a rotation is projected back onto SO(3).
  Eigen::Matrix3d rounded = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rounded = (rounded * 1e6).array().round() / 1e6;
  const Eigen::Matrix3d projected = nearest_rotation(rounded, "m.txt", 1).toRotationMatrix();
  EXPECT_LT((projected.transpose() * projected - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((projected - rounded).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_THROW(nearest_rotation(2.0 * Eigen::Matrix3d::Identity(), "m.txt", 1), Error);       // determinant 8
  EXPECT_THROW(nearest_rotation(Eigen::Vector3d(1, 1, -1).asDiagonal(), "m.txt", 1), Error);  // a reflection
}

// The published FNV-1a 64 test vectors (Fowler, Noll, Vo).
TEST(Fnv1a, MatchesThePublishedValuesAndChains) {
  EXPECT_EQ(fnv1a(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a("foobar"), 0x85944171f73967e8ULL);
  EXPECT_EQ(fnv1a("bar", fnv1a("foo")), fnv1a("foobar"));
}

}  // namespace
}  // namespace fslam::base
