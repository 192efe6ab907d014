#include "refine/panda_arm.h"

#include "core/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gf {
namespace {

Vector7d RandomJoints(Rng* rng) {
  const Vector7d lo = PandaArm::LowerLimits(), hi = PandaArm::UpperLimits();
  Vector7d q;
  for (int i = 0; i < 7; ++i) q[i] = rng->Uniform(lo[i], hi[i]);
  return q;
}

TEST(PandaArm, ReadyPoseMatchesKnownFlangeAndManipulability) {
  const Eigen::Matrix4d T = PandaForward(PandaArm::ReadyPose());
  EXPECT_NEAR(T(0, 3), 0.3069, 1e-4);
  EXPECT_NEAR(T(1, 3), 0.0, 1e-9);
  EXPECT_NEAR(T(2, 3), 0.5903, 1e-4);
  // Flange pointing down at the ready pose.
  EXPECT_NEAR(T(2, 2), -1.0, 1e-9);
  EXPECT_NEAR(Manipulability(PandaArm::ReadyPose()), 0.0802, 5e-4);
  // TCP 0.1034 below the flange's hand frame.
  const Eigen::Matrix4d hand = HandFromFlange(T);
  EXPECT_NEAR((hand.topRightCorner<3, 1>() + 0.1034 * hand.block<3, 1>(0, 2)).z(), 0.4869, 1e-4);
}

TEST(PandaArm, JacobianMatchesFiniteDifferencesOfForwardKinematics) {
  Rng rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q = RandomJoints(&rng);
    const Matrix67d J = PandaJacobian(q);
    const Eigen::Matrix4d T = PandaForward(q);
    for (int i = 0; i < 7; ++i) {
      const double h = 1e-6;
      Vector7d qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Eigen::Matrix4d Tp = PandaForward(qp), Tm = PandaForward(qm);
      const Eigen::Vector3d v = (Tp.topRightCorner<3, 1>() - Tm.topRightCorner<3, 1>()) / (2 * h);
      const Eigen::Matrix3d dR = (Tp.topLeftCorner<3, 3>() - Tm.topLeftCorner<3, 3>()) / (2 * h);
      const Eigen::Matrix3d W = dR * T.topLeftCorner<3, 3>().transpose();  // [ω]×
      EXPECT_NEAR((J.block<3, 1>(0, i) - v).norm(), 0.0, 1e-6);
      EXPECT_NEAR(
          (J.block<3, 1>(3, i) - Eigen::Vector3d(W(2, 1), W(0, 2), W(1, 0))).norm(), 0.0, 1e-6);
    }
  }
}

TEST(PandaArm, InverseRecoversRandomConfigurationsAndEverySolutionReproducesThePose) {
  Rng rng(7);
  int recovered = 0, samples = 0, solutions = 0, elbow_a1 = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Vector7d q = RandomJoints(&rng);
    const Eigen::Matrix4d T = PandaForward(q);
    ++samples;
    bool found = false;
    for (const PandaIkSolution& s : PandaInverse(T, q[6], {}, q[0])) {
      ++solutions;
      // Every returned solution reproduces the pose and respects the limits.
      ASSERT_LT((PandaForward(s.q) - T).cwiseAbs().maxCoeff(), 1e-6);
      ASSERT_EQ(JointLimitViolation(s.q), 0.0);
      if ((s.q - q).cwiseAbs().maxCoeff() < 1e-6) found = true;
      if (s.q[3] > -0.467) ++elbow_a1;
    }
    recovered += found;
  }
  // The construction is exact for every case, the mirrored elbow (q4 > −0.467) included.
  EXPECT_GE(recovered, samples * 99 / 100) << recovered << " of " << samples;
  EXPECT_GT(elbow_a1, 0);
  EXPECT_GT(solutions, 2 * samples);
}

TEST(PandaArm, ShoulderSingularityUsesTheSeedAndStaysExact) {
  Vector7d q = PandaArm::ReadyPose();
  q[1] = 0.0;  // z3 vertical: q1 and q3 only appear as a sum
  q[0] = 0.4;
  const Eigen::Matrix4d T = PandaForward(q);
  const std::vector<PandaIkSolution> solutions = PandaInverse(T, q[6], {}, 0.4);
  ASSERT_FALSE(solutions.empty());
  bool found = false;
  for (const PandaIkSolution& s : solutions) {
    EXPECT_LT((PandaForward(s.q) - T).cwiseAbs().maxCoeff(), 1e-6);
    found |= (s.q - q).cwiseAbs().maxCoeff() < 1e-6;
  }
  EXPECT_TRUE(found);
}

TEST(PandaArm, UnreachablePoseHasNoExactSolutionButARelaxedOneWithItsExcess) {
  Eigen::Matrix4d T = PandaForward(PandaArm::ReadyPose());
  T(0, 3) = 1.5;  // far beyond the ~0.855 m reach
  EXPECT_TRUE(PandaInverse(T, 0.785).empty());
  PandaIkOptions relaxed;
  relaxed.relaxed = true;
  const std::vector<PandaIkSolution> solutions = PandaInverse(T, 0.785, relaxed);
  ASSERT_FALSE(solutions.empty());
  for (const PandaIkSolution& s : solutions) EXPECT_GT(s.reach_excess, 0.3);
}

TEST(PandaArm, ManipulabilityIsLowNearTheStretchedElbow) {
  Vector7d q = PandaArm::ReadyPose();
  q[3] = -0.0698;
  q[1] = 0.0;
  EXPECT_LT(Manipulability(q), 0.01);
  EXPECT_GT(Manipulability(PandaArm::ReadyPose()), 0.07);
}

}  // namespace
}  // namespace gf
