#include "train/rigid_augmentation.h"

#include "core/gripper.h"
#include "core/rng.h"
#include "core/transform.h"

#include <gtest/gtest.h>

namespace gf {
namespace {

std::vector<Eigen::Vector3f> RandomCloud(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < n; ++i) {
    cloud.emplace_back(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(0.0, 0.2));
  }
  return cloud;
}

// The gripper's control points, moved by the grasp, expressed relative to every cloud point: the
// augmentation must not change them beyond float rounding.
TEST(RigidAugmentation, KeepsControlPointsFixedRelativeToTheCloud) {
  const GripperModel panda = LoadGripper(ResolveGripperPath("franka_panda"));
  std::vector<Eigen::Vector3f> cloud = RandomCloud(256, 3);
  Rng pose_rng(4);
  std::vector<Eigen::Matrix4d> grasps;
  for (int i = 0; i < 8; ++i) {
    grasps.push_back(MakeTransform(pose_rng.UniformRotation(), Eigen::Vector3d(0.01 * i, 0, 0.1)));
  }
  const std::vector<Eigen::Vector3f> cloud_before = cloud;
  const std::vector<Eigen::Matrix4d> grasps_before = grasps;

  RigidAugmentationOptions options;
  Rng rng(11);
  const Eigen::Matrix4d T_aug = DrawRigidAugmentation(options, rng);
  ASSERT_GT((T_aug - Eigen::Matrix4d::Identity()).norm(), 0.1);
  ApplyRigidAugmentation(T_aug, &cloud, &grasps);

  double worst = 0.0;
  for (size_t g = 0; g < grasps.size(); ++g) {
    for (const Eigen::Vector3d& c : panda.control_points) {
      const Eigen::Vector3d before = (grasps_before[g] * c.homogeneous()).head<3>();
      const Eigen::Vector3d after = (grasps[g] * c.homogeneous()).head<3>();
      for (size_t i = 0; i < cloud.size(); i += 17) {
        const double d_before = (before - cloud_before[i].cast<double>()).norm();
        const double d_after = (after - cloud[i].cast<double>()).norm();
        worst = std::max(worst, std::abs(d_before - d_after));
      }
    }
  }
  EXPECT_LT(worst, 1e-6);  // float coordinates of ~0.3 m: rounding ~3e-8 per coordinate
  // The grasp is still a rigid transform.
  for (const Eigen::Matrix4d& T : grasps) {
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  }
}

TEST(RigidAugmentation, DisabledIsTheIdentityAndDrawsAreKeyed) {
  RigidAugmentationOptions off;
  off.enabled = false;
  Rng rng(5);
  EXPECT_EQ(DrawRigidAugmentation(off, rng), Eigen::Matrix4d::Identity());

  RigidAugmentationOptions on;
  Rng a(7, 1, 42), b(7, 1, 42), c(7, 1, 43);
  const Eigen::Matrix4d Ta = DrawRigidAugmentation(on, a);
  EXPECT_EQ(Ta, DrawRigidAugmentation(on, b));
  EXPECT_NE(Ta, DrawRigidAugmentation(on, c));
  const double largest = Ta.topRightCorner<3, 1>().cwiseAbs().maxCoeff();
  EXPECT_LE(largest, on.max_translation);
}

TEST(RigidAugmentation, RotationsCoverSO3AndYawOnlyKeepsUp) {
  RigidAugmentationOptions full;
  RigidAugmentationOptions yaw;
  yaw.full_rotation = false;
  double mean_up_z = 0.0;
  for (int i = 0; i < 2000; ++i) {
    Rng rng(9, 0, i);
    const Eigen::Matrix4d T = DrawRigidAugmentation(full, rng);
    mean_up_z += T(2, 2) / 2000.0;  // z·R z: uniform in [-1, 1] for uniform rotations
    Rng rng2(9, 0, i);
    EXPECT_NEAR(DrawRigidAugmentation(yaw, rng2)(2, 2), 1.0, 1e-12);
  }
  EXPECT_NEAR(mean_up_z, 0.0, 0.06);
}

TEST(RigidAugmentation, RejectsNegativeTranslation) {
  RigidAugmentationOptions options;
  options.max_translation = -0.01;
  EXPECT_THROW(options.Check(), OptionError);
}

}  // namespace
}  // namespace gf
