#include "core/transform.h"

#include "core/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gf {
namespace {

Eigen::Matrix4d RandomTransform(Rng* rng) {
  return MakeTransform(
      rng->UniformRotation(),
      Eigen::Vector3d(rng->Uniform(-1, 1), rng->Uniform(-1, 1), rng->Uniform(-1, 1)));
}

TEST(Transform, Pose7RoundTrip) {
  Rng rng(1);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Matrix4d T = RandomTransform(&rng);
    const Pose7 pose = TransformToPose7(T);
    EXPECT_GE(pose[0], 0.0);
    EXPECT_NEAR(pose.head<4>().norm(), 1.0, 1e-12);
    EXPECT_LT((Pose7ToTransform(pose) - T).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Transform, RpyRoundTripAndConvention) {
  Rng rng(2);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d rpy(
        rng.Uniform(-kPi, kPi), rng.Uniform(-1.5, 1.5), rng.Uniform(-kPi, kPi));
    const Eigen::Matrix3d R = RpyToRotation(rpy);
    EXPECT_LT((RotationToRpy(R) - rpy).cwiseAbs().maxCoeff(), 1e-9);
  }
  // R = Rz(yaw) Ry(pitch) Rx(roll): yaw alone turns x into y.
  const Eigen::Vector3d x_turned = RpyToRotation({0, 0, kPi / 2}) * Eigen::Vector3d::UnitX();
  EXPECT_LT((x_turned - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  // Fixed axes: roll is applied first, about the original x.
  const Eigen::Matrix3d R = RpyToRotation({0.3, 0.2, 0.1});
  const Eigen::Matrix3d expected = AxisAngleRotation(Eigen::Vector3d::UnitZ(), 0.1) *
                                   AxisAngleRotation(Eigen::Vector3d::UnitY(), 0.2) *
                                   AxisAngleRotation(Eigen::Vector3d::UnitX(), 0.3);
  EXPECT_LT((R - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Transform, RpyAtGimbalLockStillReproducesRotation) {
  const Eigen::Matrix3d R = RpyToRotation({0.4, kPi / 2, -0.3});
  EXPECT_LT((RpyToRotation(RotationToRpy(R)) - R).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Transform, InverseAndComposition) {
  Rng rng(3);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix4d T = RandomTransform(&rng);
    EXPECT_LT((InvertRigid(T) * T - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_TRUE(IsRigidTransform(T));
  }
  Eigen::Matrix4d scaled = Eigen::Matrix4d::Identity();
  scaled(0, 0) = 1.1;
  EXPECT_FALSE(IsRigidTransform(scaled));
  Eigen::Matrix4d mirrored = Eigen::Matrix4d::Identity();
  mirrored(2, 2) = -1.0;
  EXPECT_FALSE(IsRigidTransform(mirrored));
}

TEST(Transform, BatchedFlatRoundTripIsRowMajor) {
  Rng rng(4);
  std::vector<Eigen::Matrix4d> transforms;
  for (int i = 0; i < 10; ++i) transforms.push_back(RandomTransform(&rng));
  const std::vector<double> flat = TransformsToFlat(transforms);
  ASSERT_EQ(flat.size(), 160u);
  EXPECT_EQ(flat[16 * 3 + 0 * 4 + 3], transforms[3](0, 3));  // row 0, column 3 = tx
  EXPECT_EQ(flat[16 * 3 + 3 * 4 + 3], 1.0);
  const std::vector<Eigen::Matrix4d> back = FlatToTransforms(flat);
  for (size_t i = 0; i < transforms.size(); ++i) EXPECT_EQ(back[i], transforms[i]);
  const std::vector<Eigen::Matrix4d> via_pose7 = Pose7ToTransforms(TransformsToPose7(transforms));
  for (size_t i = 0; i < transforms.size(); ++i) {
    EXPECT_LT((via_pose7[i] - transforms[i]).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_THROW(FlatToTransforms(std::vector<double>(15)), std::invalid_argument);
}

TEST(Transform, ZeroQuaternionIsRejected) {
  Pose7 pose = Pose7::Zero();
  EXPECT_THROW(Pose7ToTransform(pose), std::invalid_argument);
}

TEST(Transform, RotationAngleBetween) {
  const Eigen::Matrix3d a = AxisAngleRotation(Eigen::Vector3d(1, 2, 3), 0.7);
  const Eigen::Matrix3d b = a * AxisAngleRotation(Eigen::Vector3d(0, 1, 0), 0.25);
  EXPECT_NEAR(RotationAngleBetween(a, b), 0.25, 1e-12);
}

TEST(Transform, TransformPoints) {
  const Eigen::Matrix4d T =
      MakeTransform(AxisAngleRotation(Eigen::Vector3d::UnitZ(), kPi / 2), Eigen::Vector3d(1, 0, 0));
  Eigen::Matrix3Xd p(3, 1);
  p << 1, 0, 0;
  EXPECT_LT((TransformPoints(T, p).col(0) - Eigen::Vector3d(1, 1, 0)).norm(), 1e-12);
}

}  // namespace
}  // namespace gf
