#include "datagen/grasp_sim.h"

#include "core/gripper.h"
#include "core/mesh.h"
#include "core/transform.h"
#include "datagen/convex_decomposition.h"
#include "datasets/procedural.h"

#include "common/test_meshes.h"
#include <gtest/gtest.h>

#include <cmath>
#include <thread>
#include <vector>

namespace gf {
namespace {

TriangleMesh Box(const Eigen::Vector3d& size) { return testing::MakeBox(size); }

// Closed cylinder about z, centred at the origin, outward faces.
TriangleMesh Cylinder(double radius, double height, int segments) {
  TriangleMesh mesh;
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * kPi * i / segments;
    for (double z : {-0.5 * height, 0.5 * height}) {
      mesh.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), z);
    }
  }
  const int bottom = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0, 0, -0.5 * height);
  mesh.vertices.emplace_back(0, 0, 0.5 * height);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
    mesh.faces.emplace_back(b0, b1, t1);
    mesh.faces.emplace_back(b0, t1, t0);
    mesh.faces.emplace_back(bottom, b1, b0);
    mesh.faces.emplace_back(bottom + 1, t0, t1);
  }
  return mesh;
}

// A top-down grasp: approach along −z of the object, fingers closing along its x axis, the TCP at
// `tcp_obj`.
Eigen::Matrix4d TopGrasp(const GripperModel& gripper, const Eigen::Vector3d& tcp_obj) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = tcp_obj - R * Eigen::Vector3d(0, 0, gripper.tcp_depth);
  return T;
}

GripperModel Gripper(const std::string& name) { return LoadGripper(ResolveGripperPath(name)); }

struct Object {
  std::vector<HullPoints> hulls;
  MassProperties props;
};

Object MakeObject(const TriangleMesh& mesh) {
  return {DecomposeConvex(mesh, ConvexDecompositionOptions()), ComputeMassProperties(mesh)};
}

GraspTrialResult RunOnce(const GripperModel& gripper,
                         const Object& object,
                         const Eigen::Matrix4d& T_obj_grasp,
                         const GraspSimOptions& options = GraspSimOptions()) {
  GraspSimulator sim(gripper, options);
  sim.SetObject(object.hulls, object.props);
  return sim.Run(T_obj_grasp);
}

TEST(GraspSim, CentredBoxGraspIsHeld) {
  const GripperModel gripper = Gripper("franka_panda");
  const Object box = MakeObject(Box(Eigen::Vector3d(0.04, 0.05, 0.08)));
  ASSERT_EQ(box.hulls.size(), 1u);
  const GraspTrialResult r = RunOnce(gripper, box, TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.025)));
  SCOPED_TRACE(ToString(r));
  EXPECT_TRUE(r.held);
  EXPECT_EQ(r.reason, kHeld);
  EXPECT_NEAR(r.final_width, 0.04, 0.004);
  EXPECT_GT(r.contact_count, 2);
  EXPECT_LT(r.closing_linear, 0.005);
  EXPECT_LT(r.shaking_linear, 0.01);
  EXPECT_LT(r.shaking_angular, 0.1);
}

TEST(GraspSim, CentredCylinderGraspIsHeld) {
  const GripperModel gripper = Gripper("franka_panda");
  const Object cylinder = MakeObject(Cylinder(0.02, 0.08, 24));
  const GraspTrialResult r =
      RunOnce(gripper, cylinder, TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.025)));
  SCOPED_TRACE(ToString(r));
  EXPECT_TRUE(r.held);
  EXPECT_NEAR(r.final_width, 0.04, 0.004);
}

TEST(GraspSim, ClosingOnNothingIsLostWhileClosing) {
  const GripperModel gripper = Gripper("franka_panda");
  const Object box = MakeObject(Box(Eigen::Vector3d(0.04, 0.05, 0.08)));
  // Beside the box along y: the fingers close on air.
  const GraspTrialResult r =
      RunOnce(gripper, box, TopGrasp(gripper, Eigen::Vector3d(0, 0.06, 0.025)));
  SCOPED_TRACE(ToString(r));
  EXPECT_FALSE(r.held);
  EXPECT_EQ(r.reason, kLostWhileClosing);
  EXPECT_EQ(r.contact_count, 0);
}

TEST(GraspSim, SqueezedAboveThePadsIsLostWhileClosing) {
  // A flat block between the fingers but nearer the palm than the pads: the finger bodies squeeze
  // it, the pads never touch it, so it is not a grasp.
  const GripperModel gripper = Gripper("franka_panda");
  const Object block = MakeObject(Box(Eigen::Vector3d(0.04, 0.03, 0.015)));
  const double centre_z = 0.075;  // grasp frame: palm ends at 0.066, the pads start at 0.0945
  const GraspTrialResult r = RunOnce(
      gripper, block, TopGrasp(gripper, Eigen::Vector3d(0, 0, centre_z - gripper.tcp_depth)));
  SCOPED_TRACE(ToString(r));
  EXPECT_FALSE(r.held);
  EXPECT_EQ(r.reason, kLostWhileClosing);
  EXPECT_GT(r.steps, 0);  // the block is in the closing volume, so this took a simulation
}

TEST(GraspSim, TipGraspOfLongObjectFailsTheShake) {
  const GripperModel gripper = Gripper("franka_panda");
  // 25 cm long along y; the pads overlap its end by 3 mm in y and its top by 4 mm in z.
  const Object stick = MakeObject(Box(Eigen::Vector3d(0.03, 0.25, 0.03)));
  const double overlap = 0.003;
  const Eigen::Vector3d tcp(0.0,
                            0.125 + 0.5 * gripper.pad.size.y() - overlap,
                            0.015 + 0.5 * gripper.pad.size.z() - 0.004);
  const GraspTrialResult r = RunOnce(gripper, stick, TopGrasp(gripper, tcp));
  SCOPED_TRACE(ToString(r));
  EXPECT_FALSE(r.held);
  EXPECT_EQ(r.reason, kLostWhileShaking);

  // The same stick grasped at its middle is held.
  const GraspTrialResult middle =
      RunOnce(gripper, stick, TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.005)));
  SCOPED_TRACE(ToString(middle));
  EXPECT_TRUE(middle.held);
}

// Torsional pad friction resists the object turning about the closing axis, which the pitch shake
// drives: the end of a long stick (half of each pad on it), lost with the patch's own friction, is
// held with it. (Bullet
// ignores a spinning coefficient unless rolling friction is positive too; this fails if the
// simulator forgets that.)
TEST(GraspSim, PadSpinningFrictionResistsTurningInTheHand) {
  const GripperModel gripper = Gripper("franka_panda");
  const Object stick = MakeObject(Box(Eigen::Vector3d(0.03, 0.25, 0.03)));
  const Eigen::Matrix4d T_obj_grasp = TopGrasp(gripper, Eigen::Vector3d(0.0, 0.125, 0.005));
  const GraspTrialResult patch_only = RunOnce(gripper, stick, T_obj_grasp);
  GraspSimOptions options;
  options.pad_spinning_friction = 0.02;
  const GraspTrialResult torsional = RunOnce(gripper, stick, T_obj_grasp, options);
  SCOPED_TRACE(ToString(patch_only) + " | " + ToString(torsional));
  EXPECT_FALSE(patch_only.held);
  EXPECT_TRUE(torsional.held);
  EXPECT_LT(torsional.shaking_angular, 0.5 * patch_only.shaking_angular);
}

TEST(GraspSim, CloseTimeStepRefinesOnlyTheClosingAndSqueeze) {
  const GripperModel gripper = Gripper("franka_panda");
  const Object box = MakeObject(Box(Eigen::Vector3d(0.04, 0.05, 0.08)));
  const Eigen::Matrix4d T_obj_grasp = TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.025));
  const GraspSimOptions defaults;
  const GraspTrialResult coarse = RunOnce(gripper, box, T_obj_grasp);
  GraspSimOptions same = defaults;
  same.close_time_step = defaults.time_step;
  EXPECT_EQ(RunOnce(gripper, box, T_obj_grasp, same), coarse);

  GraspSimOptions fine_close = defaults;
  fine_close.close_time_step = defaults.time_step / 4;
  const GraspTrialResult fine = RunOnce(gripper, box, T_obj_grasp, fine_close);
  SCOPED_TRACE(ToString(coarse) + " | " + ToString(fine));
  EXPECT_TRUE(coarse.held);
  EXPECT_TRUE(fine.held);
  // The shake keeps its steps; the closing and the squeeze take about 4x as many.
  const int shake_steps = static_cast<int>(std::ceil(defaults.shake_period / defaults.time_step));
  const int coarse_close = coarse.steps - shake_steps;
  const int fine_close_steps = fine.steps - shake_steps;
  ASSERT_GT(coarse_close, 2);
  EXPECT_GE(fine_close_steps, 3 * coarse_close);
  EXPECT_LE(fine_close_steps, 5 * coarse_close);
}

TEST(GraspSim, SolverResidualThresholdKeepsTheVerdictsOfClearGrasps) {
  const GripperModel gripper = Gripper("franka_panda");
  const Object box = MakeObject(Box(Eigen::Vector3d(0.04, 0.05, 0.08)));
  const Object stick = MakeObject(Box(Eigen::Vector3d(0.03, 0.25, 0.03)));
  GraspSimOptions early_stop;
  early_stop.solver_iterations = 160;
  early_stop.solver_tolerance = 0.03;
  const GraspTrialResult centred =
      RunOnce(gripper, box, TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.025)), early_stop);
  const GraspTrialResult tip =
      RunOnce(gripper, stick, TopGrasp(gripper, Eigen::Vector3d(0.0, 0.125, 0.005)), early_stop);
  SCOPED_TRACE(ToString(centred) + " | " + ToString(tip));
  EXPECT_TRUE(centred.held);
  EXPECT_LT(centred.shaking_linear, 0.01);
  EXPECT_FALSE(tip.held);
  // Deterministic like every other setting.
  EXPECT_EQ(RunOnce(gripper, box, TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.025)), early_stop),
            centred);
}

// Grasps of one box: centred, off-centre, tilted, beside it, and the tip of a stick.
std::vector<Eigen::Matrix4d> MixedGrasps(const GripperModel& gripper) {
  std::vector<Eigen::Matrix4d> grasps;
  grasps.push_back(TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.025)));
  grasps.push_back(TopGrasp(gripper, Eigen::Vector3d(0.008, 0.01, 0.02)));
  Eigen::Matrix4d tilted = TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.02));
  tilted.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      tilted.topLeftCorner<3, 3>();
  grasps.push_back(tilted);
  grasps.push_back(TopGrasp(gripper, Eigen::Vector3d(0, 0.06, 0.025)));
  grasps.push_back(TopGrasp(gripper,
                            Eigen::Vector3d(0.0,
                                            0.025 + 0.5 * gripper.pad.size.y() - 0.003,
                                            0.04 + 0.5 * gripper.pad.size.z() - 0.004)));
  return grasps;
}

TEST(GraspSim, ResultsDoNotDependOnEarlierTrials) {
  const GripperModel gripper = Gripper("franka_panda");
  const Object box = MakeObject(Box(Eigen::Vector3d(0.04, 0.05, 0.08)));
  const Object stick = MakeObject(Box(Eigen::Vector3d(0.03, 0.25, 0.03)));
  const Eigen::Matrix4d a = TopGrasp(gripper, Eigen::Vector3d(0.005, 0.004, 0.02));
  const Eigen::Matrix4d b = TopGrasp(gripper, Eigen::Vector3d(0, 0.01, 0.03));

  GraspSimulator sim(gripper, GraspSimOptions());
  sim.SetObject(box.hulls, box.props);
  const GraspTrialResult first = sim.Run(a);
  sim.Run(b);
  const GraspTrialResult again = sim.Run(a);
  // Another object in between, then back.
  sim.SetObject(stick.hulls, stick.props);
  sim.Run(TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.005)));
  sim.SetObject(box.hulls, box.props);
  const GraspTrialResult after_other_object = sim.Run(a);
  const GraspTrialResult fresh = RunOnce(gripper, box, a);

  SCOPED_TRACE(ToString(first));
  EXPECT_GT(first.steps, 0);
  EXPECT_EQ(first, again);
  EXPECT_EQ(first, after_other_object);
  EXPECT_EQ(first, fresh);
}

TEST(GraspSim, TwoThreadsGiveTheSameResultsAsOne) {
  const GripperModel gripper = Gripper("franka_panda");
  const Object box = MakeObject(Box(Eigen::Vector3d(0.04, 0.05, 0.08)));
  const std::vector<Eigen::Matrix4d> grasps = MixedGrasps(gripper);

  auto run_all = [&](const std::vector<Eigen::Matrix4d>& list) {
    GraspSimulator sim(gripper, GraspSimOptions());
    sim.SetObject(box.hulls, box.props);
    std::vector<GraspTrialResult> results;
    for (const Eigen::Matrix4d& T : list) results.push_back(sim.Run(T));
    return results;
  };
  const std::vector<GraspTrialResult> serial = run_all(grasps);
  // Each thread runs the list in a different order.
  std::vector<Eigen::Matrix4d> reversed(grasps.rbegin(), grasps.rend());
  std::vector<GraspTrialResult> forward, backward;
  std::thread one([&] { forward = run_all(grasps); });
  std::thread two([&] { backward = run_all(reversed); });
  one.join();
  two.join();
  ASSERT_EQ(forward.size(), serial.size());
  ASSERT_EQ(backward.size(), serial.size());
  int held = 0;
  for (size_t i = 0; i < serial.size(); ++i) {
    SCOPED_TRACE(ToString(serial[i]));
    EXPECT_EQ(forward[i], serial[i]);
    EXPECT_EQ(backward[serial.size() - 1 - i], serial[i]);
    held += serial[i].held;
  }
  // The mix exercises both outcomes.
  EXPECT_GT(held, 0);
  EXPECT_LT(held, static_cast<int>(serial.size()));
}

TEST(GraspSim, Robotiq2f85HoldsTheBox) {
  const GripperModel gripper = Gripper("robotiq_2f85");
  const Object box = MakeObject(Box(Eigen::Vector3d(0.04, 0.05, 0.08)));
  const GraspTrialResult r = RunOnce(gripper, box, TopGrasp(gripper, Eigen::Vector3d(0, 0, 0.025)));
  SCOPED_TRACE(ToString(r));
  EXPECT_TRUE(r.held);
  EXPECT_NEAR(r.final_width, 0.04, 0.004);
  // Beside the box: nothing to close on.
  EXPECT_EQ(RunOnce(gripper, box, TopGrasp(gripper, Eigen::Vector3d(0, 0.07, 0.025))).reason,
            kLostWhileClosing);
}

TEST(GraspSim, MugIsHeldByItsBody) {
  const GripperModel gripper = Gripper("franka_panda");
  const TriangleMesh mug = GenerateProceduralObject(ObjectCategory::kMug, 1, {}).mesh;
  const Object object = MakeObject(mug);
  ASSERT_GT(object.hulls.size(), 1u);
  // Pinch the wall at the rim, approaching from above, fingers closing radially (along y, away from
  // the handle on +x).
  const MassProperties& props = object.props;
  const double rim_y = props.bbox_max.y();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d R = (Eigen::Matrix3d() << 0, 1, 0, 1, 0, 0, 0, 0, -1).finished();
  T.topLeftCorner<3, 3>() = R;  // x_grasp = y_obj, y_grasp = x_obj, z_grasp = -z_obj
  const Eigen::Vector3d tcp(0.0, rim_y - 0.004, props.bbox_max.z() - 0.012);
  T.topRightCorner<3, 1>() = tcp - R * Eigen::Vector3d(0, 0, gripper.tcp_depth);
  const GraspTrialResult r = RunOnce(gripper, object, T);
  SCOPED_TRACE(ToString(r));
  EXPECT_TRUE(r.held);
}

TEST(GraspSim, BadInputsAreRejected) {
  const GripperModel gripper = Gripper("franka_panda");
  GraspSimOptions options;
  options.time_step = 0.0;
  EXPECT_THROW(GraspSimulator(gripper, options), OptionError);
  options = GraspSimOptions();
  options.shake_period = -1.0;
  EXPECT_THROW(options.Check(), OptionError);
  options = GraspSimOptions();
  options.close_time_step = 0.05;
  EXPECT_THROW(options.Check(), OptionError);
  options = GraspSimOptions();
  options.solver_tolerance = -1.0;
  EXPECT_THROW(options.Check(), OptionError);

  GraspSimulator sim(gripper, GraspSimOptions());
  EXPECT_FALSE(sim.HasObject());
  EXPECT_THROW(sim.Run(Eigen::Matrix4d::Identity()), std::logic_error);
  const Object box = MakeObject(Box(Eigen::Vector3d(0.04, 0.05, 0.08)));
  EXPECT_THROW(sim.SetObject({}, box.props), std::invalid_argument);
  EXPECT_THROW(sim.SetObject(box.hulls, box.props, -1.0, 1.0), std::invalid_argument);
  MassProperties flat = box.props;
  flat.volume = 0.0;
  EXPECT_THROW(sim.SetObject(box.hulls, flat), std::invalid_argument);
}

}  // namespace
}  // namespace gf
