#include "evaluate/urdf_arm.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/transform.h"
#include "evaluate/execution_judge.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace gf {
namespace {

TEST(UrdfArm, ThePandaJudgeModelMatchesThePublishedKinematics) {
  const UrdfArm arm(ResolveRobotPath("panda_judge"), "panda_link0", "grasp");
  ASSERT_EQ(arm.joints(), 7);
  EXPECT_DOUBLE_EQ(arm.lower()(3), -3.0718);
  EXPECT_DOUBLE_EQ(arm.upper()(5), 3.7525);
  // The DH sanity pose: the flange (the grasp frame's origin) at (0.3069, 0, 0.5903).
  Eigen::VectorXd q(7);
  q << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
  const Eigen::Isometry3d T_base_grasp = arm.TipPose(q);
  EXPECT_NEAR(T_base_grasp.translation().x(), 0.3069, 2e-4);
  EXPECT_NEAR(T_base_grasp.translation().y(), 0.0, 1e-9);
  EXPECT_NEAR(T_base_grasp.translation().z(), 0.5903, 2e-4);
  // Pointing down; the fingers (grasp x) close along the world y there (hand turned -pi/4 - pi/2
  // about the flange, whose x is turned +pi/4 by q7).
  EXPECT_NEAR(T_base_grasp.linear().col(2).z(), -1.0, 1e-9);
  EXPECT_NEAR(std::abs(T_base_grasp.linear().col(0).y()), 1.0, 1e-9);
  // Manipulability at the ready pose (0.080 by the DH table, research notes).
  Eigen::VectorXd ready(7);
  ready << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
  EXPECT_NEAR(arm.Manipulability(ready), 0.080, 0.004);
  // Capsules on every arm link, boxes for the hand and both fingers.
  int hand = 0;
  for (const ArmCollisionShape& s : arm.shapes()) hand += s.hand;
  EXPECT_EQ(hand, 3);
  EXPECT_GT(arm.shapes().size(), 20u);
}

TEST(UrdfArm, RejectsBadRobotFiles) {
  const std::string dir = ::testing::TempDir() + "/urdf_arm_test";
  std::filesystem::create_directories(dir);
  EXPECT_THROW(UrdfArm(dir + "/none.urdf", "a", "b"), InputError);
  WriteFileAtomically(dir + "/broken.urdf", "<robot name='x'><link name='a'/>");
  EXPECT_THROW(UrdfArm(dir + "/broken.urdf", "a", "b"), InputError);
  try {
    UrdfArm(ResolveRobotPath("panda_judge"), "panda_link0", "no_such_link");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no link 'no_such_link'"), std::string::npos) << e.what();
  }
  WriteFileAtomically(dir + "/prismatic.urdf",
                      "<robot name='x'><link name='a'/><link name='b'/>"
                      "<joint name='slide' type='prismatic'><parent link='a'/><child link='b'/>"
                      "<limit lower='0' upper='1' effort='1' velocity='1'/></joint></robot>");
  try {
    UrdfArm(dir + "/prismatic.urdf", "a", "b");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'slide': type must be revolute or fixed"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace gf
