#include "datagen/grasp_sim.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "core/gripper.h"
#include "core/mesh.h"
#include "datagen/convex_decomposition.h"

namespace gf {
namespace {

constexpr double kPi = 3.14159265358979323846;

TriangleMesh Box(const Eigen::Vector3d& size) {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d sign((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5);
    mesh.vertices.push_back(size.cwiseProduct(sign));
  }
  const int quads[6][4] = {
      {0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.faces.emplace_back(q[0], q[1], q[2]);
    mesh.faces.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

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

TEST(GraspSim, ClosingOnNothingWithinTheFingersIsLostWhileClosing) {
  // The object reaches into the closing volume but sits beside the pads in y, so only the simulation
  // (not the closing-volume probe) can tell: the pads slide past its edge... or do not touch at all.
  const GripperModel gripper = Gripper("franka_panda");
  const Object box = MakeObject(Box(Eigen::Vector3d(0.04, 0.05, 0.08)));
  const double y = 0.025 + 0.5 * gripper.pad.size.y() + 0.0015;  // pads just clear of the box
  const GraspTrialResult r =
      RunOnce(gripper, box, TopGrasp(gripper, Eigen::Vector3d(0, y, 0.025)));
  SCOPED_TRACE(ToString(r));
  EXPECT_FALSE(r.held);
  EXPECT_EQ(r.reason, kLostWhileClosing);
}

TEST(GraspSim, TipGraspOfLongObjectFailsTheShake) {
  const GripperModel gripper = Gripper("franka_panda");
  // 25 cm long along y; the pads overlap its end by 3 mm in y and its top by 4 mm in z.
  const Object stick = MakeObject(Box(Eigen::Vector3d(0.03, 0.25, 0.03)));
  const double overlap = 0.003;
  const Eigen::Vector3d tcp(0.0, 0.125 + 0.5 * gripper.pad.size.y() - overlap,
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

}  // namespace
}  // namespace gf
