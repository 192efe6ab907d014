#include "refine/hand_boxes.h"

#include "core/gripper.h"
#include "core/rng.h"

#include <gtest/gtest.h>

namespace gf {
namespace {

GripperModel Panda() { return LoadGripper(ResolveGripperPath("franka_panda")); }

// A point inside the palm's first box, at its centre.
Eigen::Vector3d PalmCentre(const GripperModel& gripper) {
  return gripper.CollisionBoxes(gripper.max_opening).front().center;
}

TEST(OpenHandBoxes, SweepReachesBackAlongTheApproach) {
  const GripperModel panda = Panda();
  const OpenHandBoxes at_grasp(panda, 0.0, 0.0);
  const OpenHandBoxes swept(panda, 0.0, 0.1);
  ASSERT_TRUE(at_grasp.aligned());
  const Eigen::Vector3d palm = PalmCentre(panda);
  EXPECT_TRUE(at_grasp.Contains(palm));
  // 8 cm behind the palm, where the hand was on its way in from the pre-grasp 10 cm back.
  const Eigen::Vector3d behind = palm - Eigen::Vector3d(0, 0, 0.08);
  EXPECT_FALSE(at_grasp.Contains(behind));
  EXPECT_TRUE(swept.Contains(behind));
  EXPECT_FALSE(swept.OutsideBound(behind));
  // Ahead of the hand (+z, the direction it moves) the sweep adds nothing.
  const Eigen::Vector3d far_ahead(0, 0, 0.5);
  EXPECT_FALSE(swept.Contains(far_ahead));
  EXPECT_TRUE(swept.OutsideBound(far_ahead));
}

TEST(OpenHandBoxes, MarginGrowsEveryBox) {
  const GripperModel panda = Panda();
  const OpenHandBoxes plain(panda, 0.0, 0.0);
  const OpenHandBoxes grown(panda, 0.004, 0.0);
  const OrientedBox palm = panda.CollisionBoxes(panda.max_opening).front();
  // 2 mm above the palm's top face.
  const Eigen::Vector3d above = palm.center - Eigen::Vector3d(0, 0, 0.5 * palm.size.z() + 0.002);
  EXPECT_FALSE(plain.Contains(above));
  EXPECT_TRUE(grown.Contains(above));
}

// Boxes turned by π about z hold the same region but take the general path (the box test at 5 mm
// steps of the sweep): both paths must agree on every point.
TEST(OpenHandBoxes, TurnedBoxesAgreeWithTheAlignedBounds) {
  const GripperModel panda = Panda();
  GripperModel turned = panda;
  for (OrientedBox& box : turned.palm_boxes) box.rotation = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  for (const double sweep : {0.0, 0.1}) {
    const OpenHandBoxes aligned(panda, 0.002, sweep);
    const OpenHandBoxes general(turned, 0.002, sweep);
    ASSERT_TRUE(aligned.aligned());
    ASSERT_FALSE(general.aligned());
    Rng rng(7, 0, 0);
    int inside = 0;
    for (int i = 0; i < 20000; ++i) {
      Eigen::Vector3d p;
      p.x() = rng.Uniform(-0.12, 0.12);
      p.y() = rng.Uniform(-0.04, 0.04);
      p.z() = rng.Uniform(-0.2, 0.12);
      const bool a = aligned.Contains(p);
      ASSERT_EQ(a, general.Contains(p)) << "sweep " << sweep << " at " << p.transpose();
      inside += a;
    }
    EXPECT_GT(inside, 500) << "sweep " << sweep;  // the test saw both answers
  }
}

}  // namespace
}  // namespace gf
