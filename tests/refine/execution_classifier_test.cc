#include "refine/execution_classifier.h"

#include "core/gripper.h"
#include "core/rng.h"
#include "core/transform.h"
#include "refine/flow.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>

namespace gf {
namespace {

Scene TestScene() {
  Scene scene = LoadScene(ResolveScenePath("panda_table"));
  scene.T_world_obj(2, 3) = 0.0;  // object frame on the table, 0.5 m in front of the robot
  return scene;
}

GripperModel Panda() { return LoadGripper(ResolveGripperPath("franka_panda")); }

// A top-down grasp whose pads are centred `height` above the table at (x, y) of the object frame.
Vector6d TopDown(double x, double y, double height, double yaw = 0.0) {
  Vector6d g;
  g << x, y, height + 0.1034, kPi, 0.0, yaw;
  return g;
}

TEST(ExecutionClassifier, TopDownGraspInFrontIsReachableAndItsIkReproducesThePose) {
  const ExecutionClassifier e(TestScene(), Panda(), {});
  const ExecutionDetail d = e.Explain(TopDown(0.0, 0.0, 0.05));
  EXPECT_TRUE(d.reachable);
  EXPECT_GT(d.manipulability, 0.04);
  EXPECT_NEAR(d.logit, 100.0 * (d.manipulability - 0.04), 1e-9);
  EXPECT_GT(Sigmoid(d.logit), 0.5);
  EXPECT_LT(
      (PandaForward(d.q_grasp) - e.FlangePose(TopDown(0.0, 0.0, 0.05), 0.0)).cwiseAbs().maxCoeff(),
      1e-6);
  EXPECT_LT((PandaForward(d.q_pregrasp) - e.FlangePose(TopDown(0.0, 0.0, 0.05), 0.1))
                .cwiseAbs()
                .maxCoeff(),
            1e-6);
  // The pre-grasp is 10 cm above the grasp for a top-down approach.
  EXPECT_NEAR(PandaForward(d.q_pregrasp)(2, 3) - PandaForward(d.q_grasp)(2, 3), 0.1, 1e-6);
  EXPECT_EQ(JointLimitViolation(d.q_grasp), 0.0);
}

// With the object's cloud, a reachable top-down grasp whose palm would pass through a point on the
// way down from the pre-grasp is not reachable (and the flow's constraint keeps grasps out of such
// places); a point between the fingers, where the object is held, changes nothing.
TEST(ExecutionClassifier, ApproachThroughTheCloudIsNotExecutable) {
  const Vector6d g = TopDown(0.0, 0.0, 0.05);
  const Eigen::Matrix4d T_obj_grasp = GraspPose(g);
  const auto at = [&](const Eigen::Vector3d& p_grasp) {
    return std::vector<Eigen::Vector3f>{
        (T_obj_grasp * p_grasp.homogeneous()).head<3>().cast<float>()};
  };
  const GripperModel gripper = Panda();
  const OrientedBox& palm = gripper.palm_boxes[0];
  const Eigen::Vector3d above_palm(0.0, 0.0, palm.center.z() - 0.5 * palm.size.z() - 0.04);
  const ExecutionClassifier free(TestScene(), gripper, {}, at(gripper.closing_volume.center));
  const ExecutionDetail clear = free.Explain(g);
  EXPECT_TRUE(clear.reachable);
  EXPECT_FALSE(clear.approach_blocked);
  const ExecutionClassifier blocked(TestScene(), gripper, {}, at(above_palm));
  const ExecutionDetail d = blocked.Explain(g);
  EXPECT_FALSE(d.reachable);
  EXPECT_TRUE(d.approach_blocked);
  EXPECT_FALSE(blocked.Executable(g));
  EXPECT_LE(d.logit, -5.0);
  std::vector<char> inside;
  blocked.Feasible({g}, &inside);
  EXPECT_EQ(inside[0], 0);
  ExecutionOptions off;
  off.clear_approach = false;
  EXPECT_TRUE(ExecutionClassifier(TestScene(), gripper, off, at(above_palm)).Explain(g).reachable);
}

// Explain's verdict agrees with a brute-force search of exact IK solutions (grasp and pre-grasp in
// the same branch at a grid q7), and reachable grasps get exactly the paper's score.
TEST(ExecutionClassifier, ReachabilityMatchesAnExactSearch) {
  const ExecutionClassifier e(TestScene(), Panda(), {});
  Rng rng(33);
  int reachable = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Vector6d g = TopDown(rng.Uniform(-0.3, 0.4), rng.Uniform(-0.4, 0.4), rng.Uniform(0.03, 0.3));
    g[3] += rng.Uniform(-1.0, 1.0);
    g[4] += rng.Uniform(-1.0, 1.0);
    g[5] = rng.Uniform(-kPi, kPi);
    double best_omega = -1.0;
    for (double q7 : e.q7_grid()) {
      for (const PandaIkSolution& a : PandaInverse(e.FlangePose(g, 0.0), q7)) {
        for (const PandaIkSolution& b : PandaInverse(e.FlangePose(g, 0.1), q7)) {
          if (a.branch == b.branch) {
            best_omega = std::max(best_omega, std::min(Manipulability(a.q), Manipulability(b.q)));
          }
        }
      }
    }
    const ExecutionDetail d = e.Explain(g);
    const bool exact = best_omega >= 0.0 && d.table_penetration == 0.0;
    EXPECT_EQ(d.reachable, exact) << trial;
    if (exact) {
      ++reachable;
      EXPECT_NEAR(d.manipulability, best_omega, 1e-12);
      EXPECT_NEAR(d.logit, 100.0 * (best_omega - 0.04), 1e-9);
    }
  }
  EXPECT_GT(reachable, 5);
  EXPECT_LT(reachable, 40);
}

// Explain keeps recent results by grasp: whatever the order of the calls, how many grasps share
// its slots and how many threads ask, every verdict, score and gradient equals a fresh search.
TEST(ExecutionClassifier, CachedResultsEqualAFreshSearch) {
  const std::vector<Eigen::Vector3f> cloud = {Eigen::Vector3f(0.0f, 0.0f, 0.04f),
                                              Eigen::Vector3f(0.02f, 0.01f, 0.06f)};
  ExecutionOptions options;
  options.threads = 2;
  const ExecutionClassifier e(TestScene(), Panda(), options, cloud);
  Rng rng(34);
  std::vector<Vector6d> grasps;
  for (int i = 0; i < 600; ++i) {
    Vector6d g = TopDown(rng.Uniform(-0.3, 0.4), rng.Uniform(-0.4, 0.4), rng.Uniform(0.0, 0.3));
    g[3] += rng.Uniform(-1.0, 1.0);
    g[4] += rng.Uniform(-1.0, 1.0);
    g[5] = rng.Uniform(-kPi, kPi);
    grasps.push_back(g);
  }
  grasps.push_back(grasps[0]);
  std::vector<double> first, second;
  std::vector<Vector6d> first_gradients, second_gradients;
  std::vector<char> inside;
  e.Evaluate(grasps, &first, &first_gradients);
  e.Feasible(grasps, &inside);
  e.Evaluate(grasps, &second, &second_gradients);
  int reachable = 0;
  for (size_t i = 0; i < grasps.size(); ++i) {
    const ExecutionDetail fresh = e.Search(grasps[i]);
    EXPECT_EQ(first[i], fresh.logit) << i;
    EXPECT_EQ(second[i], fresh.logit) << i;
    EXPECT_EQ(first_gradients[i], second_gradients[i]) << i;
    EXPECT_EQ(inside[i] != 0, fresh.reachable) << i;
    EXPECT_EQ(e.Explain(grasps[i]).q_grasp, fresh.q_grasp) << i;
    reachable += fresh.reachable ? 1 : 0;
  }
  EXPECT_GT(reachable, 20);
  EXPECT_LT(reachable, 580);
}

TEST(ExecutionClassifier, GripperInTheTableIsNotExecutable) {
  const ExecutionClassifier e(TestScene(), Panda(), {});
  const ExecutionDetail d = e.Explain(TopDown(0.0, 0.0, -0.02));  // pads 2 cm below the top
  EXPECT_FALSE(d.reachable);
  EXPECT_GT(d.table_penetration, 0.02);
  // Unexecutable: at most σ(−K_u), and lower the deeper the gripper is in the table.
  EXPECT_LT(d.logit, -5.0);
  EXPECT_LT(e.Explain(TopDown(0.0, 0.0, -0.04)).logit, d.logit - 1.0);
  // From below the table (approach +z): the hand sits in the table.
  Vector6d below;
  below << 0.0, 0.0, -0.15, 0.0, 0.0, 0.0;
  EXPECT_LT(e.Explain(below).logit, -5.0);
}

// The exit gradient is the table penetration's: a top-down grasp in the table gets out by moving
// up (−1 per metre of height) and does not change depth when it moves sideways; a grasp well
// above the table has none.
TEST(ExecutionClassifier, ExitGradientPointsIntoTheTable) {
  const ExecutionClassifier e(TestScene(), Panda(), {});
  std::vector<Vector6d> gradients;
  e.ExitGradients({TopDown(0.0, 0.0, -0.02), TopDown(0.0, 0.0, 0.1)}, &gradients);
  ASSERT_EQ(gradients.size(), 2u);
  EXPECT_NEAR(gradients[0][2], -1.0, 1e-6);
  EXPECT_NEAR(gradients[0][0], 0.0, 1e-6);
  EXPECT_NEAR(gradients[0][1], 0.0, 1e-6);
  EXPECT_EQ(gradients[1], Vector6d::Zero());
}

TEST(ExecutionClassifier, UnreachableScoreFallsSmoothlyWithDistance) {
  const ExecutionClassifier e(TestScene(), Panda(), {});
  double previous = 1e9;
  for (double x : {0.45, 0.55, 0.65, 0.75}) {  // 0.95 … 1.25 m from the base
    const ExecutionDetail d = e.Explain(TopDown(x, 0.0, 0.05));
    EXPECT_FALSE(d.reachable) << x;
    EXPECT_LT(d.logit, previous) << x;
    EXPECT_TRUE(std::isfinite(d.logit));
    previous = d.logit;
  }
}

TEST(ExecutionClassifier, GradientMatchesFiniteDifferencesOfTheFullScore) {
  ExecutionOptions options;
  const ExecutionClassifier e(TestScene(), Panda(), options);
  Rng rng(21);
  int checked = 0, matched = 0;
  for (int trial = 0; trial < 16; ++trial) {
    // Around the object, some reachable, some beyond reach, tilted approaches.
    Vector6d g = TopDown(rng.Uniform(-0.2, 0.5), rng.Uniform(-0.3, 0.3), rng.Uniform(0.03, 0.2));
    g[3] += rng.Uniform(-0.6, 0.6);
    g[4] += rng.Uniform(-0.6, 0.6);
    g[5] = rng.Uniform(-kPi, kPi);
    std::vector<double> logits;
    std::vector<Vector6d> grads;
    e.Evaluate({g}, &logits, &grads);
    Vector6d numeric;
    for (int k = 0; k < 6; ++k) {
      Vector6d p = g, m = g;
      p[k] += 1e-5;
      m[k] -= 1e-5;
      numeric[k] = (e.Explain(p).logit - e.Explain(m).logit) / 2e-5;
    }
    ++checked;
    const double error = (grads[0] - numeric).norm();
    if (error <= 1e-3 * (1.0 + numeric.norm())) ++matched;
    EXPECT_GT(grads[0].norm(), 0.0);
  }
  // Only grasps whose best (q7, branch) changes within ±1e-5 may differ: rare.
  EXPECT_GE(matched, checked - 1) << matched << " of " << checked;
}

TEST(ExecutionClassifier, FlowPullsUnreachableGraspsTowardTheRobot) {
  const ExecutionClassifier e(TestScene(), Panda(), {});
  FlowOptions options;
  options.steps = 30;
  options.eta_translation = 1e-4;
  options.eta_rotation = 1e-3;
  const std::vector<Vector6d> start = {TopDown(0.5, 0.0, 0.05), TopDown(0.45, 0.2, 0.08)};
  const ScoreBatch before = ScoreGrasps({&e}, start, false);
  const FlowResult result = RunGraspFlow({&e}, start, options);
  for (size_t i = 0; i < start.size(); ++i) {
    EXPECT_GT(result.final_scores.logits[0][i], before.logits[0][i] + 1.0);
    EXPECT_LT(result.grasps[i][0], start[i][0]);  // moved back toward the base
  }
}

TEST(ExecutionClassifier, ClosestExecutableTurnsAGraspFromBelowOverTheObject) {
  const ExecutionClassifier e(TestScene(), Panda(), {});
  const GripperModel gripper = Panda();
  // Pads 4 cm above the table, approaching from below at 60° from vertical: the palm is under the
  // table, so E rejects it.
  Vector6d below;
  below << 0.0, 0.0, 0.0, 0.0, 0.0, 0.0;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(kPi / 3, Eigen::Vector3d::UnitX()).matrix();
  const Eigen::Vector3d tcp(0.0, 0.0, 0.04);
  T.topRightCorner<3, 1>() = tcp - gripper.tcp_depth * T.block<3, 1>(0, 2);
  below = GraspCoordinates(T);
  ASSERT_FALSE(e.Executable(below));
  const std::optional<Vector6d> closest = e.ClosestExecutable(below);
  ASSERT_TRUE(closest.has_value());
  EXPECT_TRUE(e.Executable(*closest));
  const Eigen::Matrix4d T_closest = GraspPose(*closest);
  // Same contact line: the TCP stays and the closing axis stays (up to the finger flip).
  EXPECT_LT(
      (T_closest.block<3, 1>(0, 3) + gripper.tcp_depth * T_closest.block<3, 1>(0, 2) - tcp).norm(),
      1e-9);
  EXPECT_NEAR(std::abs(T_closest.block<3, 1>(0, 0).dot(T.block<3, 1>(0, 0))), 1.0, 1e-9);
  // The approach now points down (from above the table).
  EXPECT_LT(T_closest(2, 2), 0.0);
  // An executable grasp is returned as it is; one far out of reach has no executable turn.
  const Vector6d top = TopDown(0.0, 0.0, 0.05);
  ASSERT_TRUE(e.Executable(top));
  EXPECT_EQ(*e.ClosestExecutable(top), top);
  EXPECT_FALSE(e.ClosestExecutable(TopDown(1.5, 0.0, 0.05)).has_value());
}

}  // namespace
}  // namespace gf
