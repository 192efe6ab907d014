#include "refine/closing_contact.h"

#include "core/gripper.h"
#include "core/transform.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace gf {
namespace {

GripperModel Panda() { return LoadGripper(ResolveGripperPath("franka_panda")); }

// A 2 cm cube of 5×5×5 points centred at the origin (a block lying on z = −0.01).
std::vector<Eigen::Vector3f> Block() {
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k)
        cloud.emplace_back(-0.01f + 0.005f * i, -0.01f + 0.005f * j, -0.01f + 0.005f * k);
  return cloud;
}

// A top-down grasp (approach −z) whose TCP is `height` above the origin.
Vector6d TopDown(double height, double yaw = 0.0) {
  Vector6d g;
  g << 0.0, 0.0, height + Panda().tcp_depth, kPi, 0.0, yaw;
  return g;
}

TEST(ClosingContact, CountsThePointsBetweenTheFingersAndMeasuresTheGap) {
  const GripperModel panda = Panda();
  const ClosingContact contact(Block(), panda.closing_volume, 1);
  // The TCP 2 mm below the block's centre (the fingertips below its bottom): every point lies
  // between the open pads (8 cm × 2.1 cm × 4.6 cm).
  EXPECT_EQ(contact.PointsInside(TopDown(-0.002)), 125);
  EXPECT_EQ(contact.Gap(TopDown(-0.002)), 0.0);
  // Lifted so that the fingertips (8.9 mm below the TCP) are 2 cm above the block's top (z = 0.01):
  // nothing inside, and the gap is exactly those 2 cm.
  const double tip_below_tcp = panda.fingertip_depth - panda.tcp_depth;
  const Vector6d above = TopDown(0.01 + tip_below_tcp + 0.02);
  EXPECT_EQ(contact.PointsInside(above), 0);
  Vector6d gradient;
  EXPECT_NEAR(contact.Gap(above, &gradient), 0.02, 1e-7);
  // Moving down closes the gap one for one; sideways it does not change.
  EXPECT_NEAR(gradient[2], 1.0, 1e-9);
  EXPECT_NEAR(gradient[0], 0.0, 1e-9);
  EXPECT_NEAR(gradient[1], 0.0, 1e-9);
}

TEST(ClosingContact, TheGradientIsExact) {
  const ClosingContact contact(Block(), Panda().closing_volume, 3);
  // Off to the side, tilted, and above: the gap's nearest points are corners and edges.
  Vector6d g;
  g << 0.035, -0.02, 0.16, kPi - 0.3, 0.2, 0.4;
  Vector6d gradient;
  const double gap = contact.Gap(g, &gradient);
  ASSERT_GT(gap, 0.005);
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Vector6d plus = g, minus = g;
    plus[k] += h;
    minus[k] -= h;
    EXPECT_NEAR(gradient[k], (contact.Gap(plus) - contact.Gap(minus)) / (2 * h), 1e-5) << k;
  }
}

// min_points: the gap is 0 only once that many points are inside; fewer points than asked for
// leave a gap, to the farthest of them.
TEST(ClosingContact, MinPointsSetsHowMuchOfTheObjectMustBeInside) {
  const GripperModel panda = Panda();
  // The fingertips 1 mm below the block's top: one layer of 25 points lies inside.
  const double tip_below_tcp = panda.fingertip_depth - panda.tcp_depth;
  const Vector6d shallow = TopDown(0.01 + tip_below_tcp - 0.001);
  EXPECT_EQ(ClosingContact(Block(), panda.closing_volume, 1).PointsInside(shallow), 25);
  EXPECT_EQ(ClosingContact(Block(), panda.closing_volume, 25).Gap(shallow), 0.0);
  EXPECT_NEAR(ClosingContact(Block(), panda.closing_volume, 26).Gap(shallow), 0.004, 1e-7);
  const std::vector<Eigen::Vector3f> two = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0, 0, 0.5)};
  EXPECT_GT(ClosingContact(two, panda.closing_volume, 5).Gap(TopDown(0.0)), 0.3);
  EXPECT_THROW(ClosingContact(two, panda.closing_volume, 0), std::invalid_argument);
}

}  // namespace
}  // namespace gf
