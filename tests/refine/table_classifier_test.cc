#include "refine/table_classifier.h"

#include "core/gripper.h"
#include "core/transform.h"
#include "refine/execution_classifier.h"
#include "refine/flow.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>

namespace gf {
namespace {

Scene TestScene() {
  Scene scene = LoadScene(ResolveScenePath("panda_table"));
  scene.T_world_obj(2, 3) = scene.table_height;  // the object frame's origin on the table
  return scene;
}

GripperModel Panda() { return LoadGripper(ResolveGripperPath("franka_panda")); }

// A top-down grasp whose pads are centred `height` above the table at (x, y).
Vector6d TopDown(double x, double y, double height) {
  Vector6d g;
  g << x, y, height + 0.1034, kPi, 0.0, 0.0;
  return g;
}

// Top-down, the fingertips are the lowest: the penetration falls one for one with the height
// and is zero once they clear the table; E's table term is the same function.
TEST(TableClearance, TopDownFingertipsSetTheDepth) {
  const Scene scene = TestScene();
  const TableClearance clearance(scene, Panda(), 0.10, 0.0);
  const double at_0 = clearance.Penetration(TopDown(0, 0, 0.0));
  const double at_2mm = clearance.Penetration(TopDown(0, 0, 0.002));
  EXPECT_GT(at_2mm, 0.0);
  EXPECT_NEAR(at_0 - at_2mm, 0.002, 1e-12);
  EXPECT_EQ(clearance.Penetration(TopDown(0, 0, at_0 + 1e-4)), 0.0);
  const ExecutionClassifier e(scene, Panda(), {});
  EXPECT_EQ(e.TablePenetration(TopDown(0, 0, 0.0)), at_0);
  // A margin raises the table.
  EXPECT_NEAR(TableClearance(scene, Panda(), 0.10, 0.005).Penetration(TopDown(0, 0, 0.0)),
              at_0 + 0.005,
              1e-12);
}

// A grasp approaching upwards at 60° from the horizontal, 15 cm up: clear at the grasp, its palm in
// the table at the pre-grasp. The analytic gradient matches central differences of the depth (the
// hand turned 0.2 rad about its approach, so that no two corners are equally low: at a tie the
// depth has a kink).
TEST(TableClearance, ThePregraspCountsAndTheGradientIsExact) {
  const Scene scene = TestScene();
  const Eigen::Vector3d z_approach(0.5, 0.0, std::sqrt(0.75));
  const Eigen::Vector3d x_closing = Eigen::Vector3d::UnitY();
  Eigen::Matrix3d R;
  R << x_closing, z_approach.cross(x_closing), z_approach;
  R = R * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t = Eigen::Vector3d(0, 0, 0.15) - 0.1034 * z_approach;
  const Vector6d g = GraspCoordinates(MakeTransform(R, t));
  EXPECT_EQ(TableClearance(scene, Panda(), 0.0, 0.0).Penetration(g), 0.0);
  const TableClearance clearance(scene, Panda(), 0.10, 0.0);
  Vector6d gradient;
  const double depth = clearance.Penetration(g, &gradient);
  EXPECT_GT(depth, 0.01);
  for (int k = 0; k < 6; ++k) {
    Vector6d plus = g, minus = g;
    plus[k] += 1e-6;
    minus[k] -= 1e-6;
    const double numeric = (clearance.Penetration(plus) - clearance.Penetration(minus)) / 2e-6;
    EXPECT_NEAR(gradient[k], numeric, 1e-6) << k;
  }
}

TEST(TableClassifier, ClearGraspsAreFeasibleAndTheRestScoreByTheirDepth) {
  const Scene scene = TestScene();
  const ExecutionOptions options;
  const TableClassifier t(scene, Panda(), options);
  const std::vector<Vector6d> grasps = {TopDown(0, 0, 0.05), TopDown(0, 0, 0.0)};
  std::vector<double> logits;
  std::vector<Vector6d> gradients;
  t.Evaluate(grasps, &logits, &gradients);
  EXPECT_EQ(logits[0], TableClassifier::kClearLogit);
  EXPECT_EQ(gradients[0], Vector6d::Zero());
  const double depth = t.clearance().Penetration(grasps[1]);
  EXPECT_DOUBLE_EQ(logits[1], -options.unexecutable_offset - options.table_gain * depth);
  EXPECT_GT(gradients[1][2], 0.0);  // up, out of the table
  std::vector<char> inside;
  t.Feasible(grasps, &inside);
  EXPECT_EQ(inside, (std::vector<char>{1, 0}));
  std::vector<Vector6d> exits;
  t.ExitGradients({grasps[1]}, &exits);
  Vector6d step = grasps[1] - 1e-3 * exits[0] / exits[0].norm();
  EXPECT_LT(t.clearance().Penetration(step), depth);
}

// A field that pulls grasps down into the table, composed with T: the flow's constraint keeps every
// grasp that starts clear of the table out of it, while the field moves it as far down as T lets
// it; the field alone drives the grasps deep into the table.
TEST(TableClassifier, TheFlowKeepsClearGraspsOutOfTheTable) {
  const Scene scene = TestScene();
  const TableClassifier t(scene, Panda(), ExecutionOptions{});
  LogisticField down;
  down.name = "down";
  down.offset = 2.0;
  down.slope << 0, 0, -300.0, 0, 0, 0;
  const AnalyticClassifier field(down);
  std::vector<Vector6d> start;
  for (int i = 0; i < 8; ++i) start.push_back(TopDown(0.01 * i, -0.01 * i, 0.03 + 0.005 * i));
  FlowOptions options;
  options.steps = 40;
  options.keep = "last";
  const FlowResult alone = RunGraspFlow({&field}, start, options);
  const FlowResult with_t = RunGraspFlow({&field, &t}, start, options);
  for (size_t i = 0; i < start.size(); ++i) {
    EXPECT_GT(t.clearance().Penetration(alone.grasps[i]), 0.05) << i;
    EXPECT_EQ(t.clearance().Penetration(with_t.grasps[i]), 0.0) << i;
    EXPECT_LT(with_t.grasps[i][2], start[i][2] - 0.01) << i;  // it did move down
  }
  EXPECT_GT(with_t.halved_steps + with_t.dropped_steps + with_t.slid_steps, 0);
}

}  // namespace
}  // namespace gf
