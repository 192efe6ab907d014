#include "refine/sampler_scene.h"

#include "core/gripper.h"
#include "core/transform.h"
#include "refine/samplers.h"
#include "refine/scene.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gf {
namespace {

GripperModel Panda() { return LoadGripper(ResolveGripperPath("franka_panda")); }

// The lowest z, in the grasp frame, of the open gripper's collision boxes.
double LowestCornerZ(const GripperModel& gripper) {
  double lowest = 1e9;
  for (const OrientedBox& box : gripper.CollisionBoxes(gripper.max_opening)) {
    for (const Eigen::Vector3d& c : box.Corners()) lowest = std::min(lowest, c.z());
  }
  return lowest;
}

// The table z = 0 of the world, the object frame 2 cm above it: the object's plane is z = −0.02.
SamplerScene TableScene() {
  Scene scene;
  scene.T_world_obj.topRightCorner<3, 1>() = Eigen::Vector3d(0.5, 0.0, 0.02);
  SamplerScene s;
  s.table_obj = TableInObjectFrame(scene);
  return s;
}

Eigen::Matrix4d TopDown(double height) {  // approach −z, origin at `height` (object frame)
  return MakeTransform(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(),
                       Eigen::Vector3d(0, 0, height));
}

TEST(TableInObjectFrame, TurnedObject) {
  Scene scene;
  scene.table_height = 0.7;
  const Eigen::Matrix3d R = AxisAngleRotation(Eigen::Vector3d(1, 2, 3).normalized(), 0.8);
  scene.T_world_obj = MakeTransform(R, Eigen::Vector3d(0.5, 0.1, 0.75));
  const TablePlane plane = TableInObjectFrame(scene);
  EXPECT_NEAR(plane.normal.norm(), 1.0, 1e-12);
  // Points 0 and 3 cm above the table, given in the object frame.
  for (double above : {0.0, 0.03}) {
    const Eigen::Vector3d p_world(0.4, -0.2, 0.7 + above);
    const Eigen::Vector3d p_obj = R.transpose() * (p_world - Eigen::Vector3d(0.5, 0.1, 0.75));
    EXPECT_NEAR(plane.SignedDistance(p_obj), above, 1e-12);
  }
}

TEST(SceneGraspFilter, TableRuleAtTheGraspAndThePreGrasp) {
  const GripperModel gripper = Panda();
  const SceneGraspFilter filter(TableScene(), gripper, SceneRuleOptions{});
  // Top-down: fingertips at height − fingertip_depth.
  EXPECT_EQ(filter.Check(TopDown(gripper.fingertip_depth)), GraspRule::kKept);
  EXPECT_EQ(filter.Check(TopDown(gripper.fingertip_depth - 0.03)), GraspRule::kTable);
  // From below, the gripper's lowest point 5 cm above the table: the pre-grasp 10 cm back is in it.
  const double origin = -0.02 + 0.05 - LowestCornerZ(gripper);
  const Eigen::Matrix4d up =
      MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, origin));
  EXPECT_EQ(filter.Check(up), GraspRule::kPregraspTable);
  SceneRuleOptions short_pregrasp;
  short_pregrasp.pregrasp_distance = 0.04;
  EXPECT_EQ(SceneGraspFilter(TableScene(), gripper, short_pregrasp).Check(up), GraspRule::kKept);
  SceneRuleOptions off;
  off.table = false;
  EXPECT_EQ(SceneGraspFilter(TableScene(), gripper, off).Check(TopDown(0.0)), GraspRule::kKept);
}

TEST(SceneGraspFilter, ViewRuleKeepsTheObservedSide) {
  const GripperModel gripper = Panda();
  SamplerScene scene;
  scene.cameras_obj = {Eigen::Vector3d(0.5, 0.0, 0.5)};
  const SceneGraspFilter filter(scene, gripper, SceneRuleOptions{});
  EXPECT_EQ(filter.Check(TopDown(0.2)), GraspRule::kKept);
  // From below (approach +z): the way back points away from the camera.
  EXPECT_EQ(filter.Check(MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.2))),
            GraspRule::kUnobserved);
  // From +x, horizontal (approach −x): 45° off the camera at the TCP.
  Eigen::Matrix3d R;
  R.col(2) = -Eigen::Vector3d::UnitX();
  R.col(0) = Eigen::Vector3d::UnitY();
  R.col(1) = R.col(2).cross(R.col(0));
  const Eigen::Matrix4d side = MakeTransform(R, Eigen::Vector3d(gripper.tcp_depth, 0, 0));
  EXPECT_EQ(filter.Check(side), GraspRule::kKept);
  SceneRuleOptions narrow;
  narrow.view_angle = 0.5;  // 29°
  EXPECT_EQ(SceneGraspFilter(scene, gripper, narrow).Check(side), GraspRule::kUnobserved);
  narrow.view_angle = 0.9;  // 52°
  EXPECT_EQ(SceneGraspFilter(scene, gripper, narrow).Check(side), GraspRule::kKept);
}

// The approach rule, in the grasp frame (T_obj_grasp the identity): a point the hand reaches on
// its way in from the pre-grasp (behind the palm, up to pregrasp_distance back; or inside a finger
// at the grasp) is struck, one between the fingers or beyond the pre-grasp is not, and the rule is
// off without the cloud or with clear_approach false.
TEST(SceneGraspFilter, ApproachRuleDropsAHandThatStrikesTheCloudOnTheWayIn) {
  const GripperModel gripper = Panda();
  const SamplerScene no_scene;
  ASSERT_FALSE(gripper.palm_boxes.empty());
  ASSERT_FALSE(gripper.finger_boxes.empty());
  const OrientedBox& palm = gripper.palm_boxes[0];
  const double palm_back = palm.center.z() - 0.5 * palm.size.z();
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  const auto check = [&](const Eigen::Vector3d& p, const SceneRuleOptions& options) {
    return SceneGraspFilter(no_scene, gripper, options, {p.cast<float>()}).Check(I);
  };
  const SceneRuleOptions on;
  // 5 cm behind the palm: the hand passes through it between the pre-grasp and the grasp.
  const Eigen::Vector3d in_path(palm.center.x(), palm.center.y(), palm_back - 0.05);
  EXPECT_EQ(check(in_path, on), GraspRule::kApproach);
  // Inside the +x finger at the grasp itself, in front of the palm.
  const OrientedBox& finger = gripper.finger_boxes[0];
  ASSERT_GT(finger.center.z(), palm.center.z() + 0.5 * palm.size.z());
  EXPECT_EQ(check(finger.center, on), GraspRule::kApproach);
  // Between the fingers (the object being grasped), and behind the pre-grasp.
  EXPECT_EQ(check(gripper.closing_volume.center, on), GraspRule::kKept);
  const Eigen::Vector3d behind(in_path.x(), in_path.y(), palm_back - on.pregrasp_distance - 0.01);
  EXPECT_EQ(check(behind, on), GraspRule::kKept);
  // A shorter pre-grasp does not reach the point 5 cm back.
  SceneRuleOptions short_pregrasp;
  short_pregrasp.pregrasp_distance = 0.03;
  EXPECT_EQ(check(in_path, short_pregrasp), GraspRule::kKept);
  SceneRuleOptions off;
  off.clear_approach = false;
  EXPECT_EQ(check(in_path, off), GraspRule::kKept);
  EXPECT_EQ(SceneGraspFilter(no_scene, gripper, on).Check(I), GraspRule::kKept);
  // The same point seen from a grasp turned and moved: the rule works in the object frame.
  const Eigen::Matrix4d T_obj_grasp =
      MakeTransform(AxisAngleRotation(Eigen::Vector3d(1, 2, 3).normalized(), 0.8),
                    Eigen::Vector3d(0.1, -0.2, 0.3));
  const Eigen::Vector3d p_obj = (T_obj_grasp * in_path.homogeneous()).head<3>();
  EXPECT_EQ(SceneGraspFilter(no_scene, gripper, on, {p_obj.cast<float>()}).Check(T_obj_grasp),
            GraspRule::kApproach);
  SamplerCounts counts;
  SceneGraspFilter(no_scene, gripper, on).Count(GraspRule::kApproach, &counts);
  EXPECT_EQ(counts.approach, 1);
}

TEST(OrientNormalsToCameras, FacesTheCameraThatSeesTheSurfaceSquarely) {
  // A bowl's floor seen from above: the centroid rule would point its normals down.
  const std::vector<Eigen::Vector3f> points = {Eigen::Vector3f(0, 0, 0),
                                               Eigen::Vector3f(0.1, 0, 0)};
  std::vector<Eigen::Vector3f> normals = {Eigen::Vector3f(0.1f, 0, -1).normalized(),
                                          Eigen::Vector3f(0, 0, 1)};
  OrientNormalsToCameras(
      points, {Eigen::Vector3d(1.0, 0, 0), Eigen::Vector3d(0, 0, 1.0)}, &normals);
  EXPECT_GT(normals[0].z(), 0.9f);
  EXPECT_FLOAT_EQ(normals[1].z(), 1.0f);
  std::vector<Eigen::Vector3f> unchanged = {Eigen::Vector3f(0, 0, -1), Eigen::Vector3f(0, 0, -1)};
  OrientNormalsToCameras(points, {}, &unchanged);
  EXPECT_FLOAT_EQ(unchanged[0].z(), -1.0f);
}

// A 4×5×12 cm box standing on the table (object frame at its centre), points 4 mm apart, seen
// from 4 cameras 40° above the table.
std::vector<Eigen::Vector3f> StandingBox() {
  std::vector<Eigen::Vector3f> points;
  const Eigen::Vector3f h(0.02f, 0.025f, 0.06f);
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const int nu = static_cast<int>(2 * h[u] / 0.004f), nv = static_cast<int>(2 * h[v] / 0.004f);
    for (int side = -1; side <= 1; side += 2) {
      for (int i = 0; i <= nu; ++i) {
        for (int j = 0; j <= nv; ++j) {
          Eigen::Vector3f p;
          p[axis] = side * h[axis];
          p[u] = -h[u] + 2 * h[u] * i / nu;
          p[v] = -h[v] + 2 * h[v] * j / nv;
          if (!(axis == 2 && side < 0)) points.push_back(p);  // the cameras never see the bottom
        }
      }
    }
  }
  return points;
}

TEST(SampleGrasps, SceneRulesHoldAndAreCounted) {
  const GripperModel gripper = Panda();
  Scene table;
  table.T_world_obj.topRightCorner<3, 1>() = Eigen::Vector3d(0.5, 0.0, 0.06);
  SamplerScene scene;
  scene.table_obj = TableInObjectFrame(table);
  for (int k = 0; k < 4; ++k) {
    const double azimuth = k * 0.5 * 3.14159265;
    scene.cameras_obj.push_back(0.6 * Eigen::Vector3d(std::cos(azimuth) * std::cos(0.7),
                                                      std::sin(azimuth) * std::cos(0.7),
                                                      std::sin(0.7)));
  }
  const std::vector<Eigen::Vector3f> cloud = StandingBox();
  for (const char* name : {"gpd", "antipodal", "uniform"}) {
    SamplerOptions options;
    options.sampler = name;
    options.count = 20;
    options.threads = 2;
    SamplerCounts counts;
    const std::vector<Eigen::Matrix4d> grasps =
        SampleGrasps(cloud, gripper, options, 5, "box_000", scene, &counts);
    ASSERT_EQ(grasps.size(), 20u) << name << ": " << counts.Summary();
    EXPECT_EQ(counts.kept, 20) << name;
    EXPECT_EQ(counts.attempts,
              counts.no_grasp + counts.table + counts.pregrasp_table + counts.unobserved +
                  counts.approach + counts.kept)
        << name;
    const SceneGraspFilter with_cloud(scene, gripper, options.scene_rules, cloud);
    for (const Eigen::Matrix4d& T : grasps)
      EXPECT_EQ(with_cloud.Check(T), GraspRule::kKept) << name;
    if (std::string(name) == "uniform") {
      EXPECT_GT(counts.table, 0) << counts.Summary();
      EXPECT_GT(counts.unobserved, 0) << counts.Summary();
    }
    for (const Eigen::Matrix4d& T : grasps) {
      // World heights of the open gripper's box corners, at the grasp and 10 cm back.
      const Eigen::Vector3d up_grasp =
          T.topLeftCorner<3, 3>().transpose() * Eigen::Vector3d::UnitZ();
      double lowest = 1e9;
      for (const OrientedBox& box : gripper.CollisionBoxes(gripper.max_opening)) {
        for (const Eigen::Vector3d& c : box.Corners()) {
          lowest = std::min({lowest, up_grasp.dot(c), up_grasp.dot(c) - 0.1 * up_grasp.z()});
        }
      }
      EXPECT_GE(T(2, 3) + 0.06 + lowest, -1e-9) << name;
      EXPECT_LT(T(2, 2), 0.95) << name;  // never straight up from below
    }
    // One thread: the same grasps and the same counts.
    options.threads = 1;
    SamplerCounts again_counts;
    const std::vector<Eigen::Matrix4d> again =
        SampleGrasps(cloud, gripper, options, 5, "box_000", scene, &again_counts);
    ASSERT_EQ(again.size(), grasps.size());
    for (size_t i = 0; i < grasps.size(); ++i) EXPECT_EQ(again[i], grasps[i]) << name;
    EXPECT_EQ(again_counts.attempts, counts.attempts) << name;
    EXPECT_EQ(again_counts.table, counts.table) << name;
  }
}

TEST(SamplerCounts, SummaryNamesTheRules) {
  SamplerCounts counts;
  counts.attempts = 10;
  counts.no_grasp = 4;
  counts.table = 3;
  counts.kept = 3;
  EXPECT_EQ(counts.Summary(), "10 attempts: 4 found nothing, 3 below the table, 3 kept");
  counts.approach = 2;
  EXPECT_EQ(counts.Summary(),
            "10 attempts: 4 found nothing, 3 below the table, 2 with the hand passing through the "
            "cloud on the approach, 3 kept");
}

}  // namespace
}  // namespace gf

namespace gf {
namespace {

TEST(LevelClosingAxis, TurnsANearlyLevelAxisIntoTheTable) {
  TablePlane table;
  Eigen::Matrix3d R = AxisAngleRotation(Eigen::Vector3d::UnitY(), -0.12);  // x leans 7° up
  const Eigen::Matrix3d levelled = LevelClosingAxis(R, table, 0.35);
  EXPECT_NEAR(levelled.col(0).z(), 0.0, 1e-12);
  EXPECT_NEAR((levelled.transpose() * levelled - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(levelled.col(0).dot(R.col(0)), std::cos(0.12), 1e-9);  // the smallest turn
  const Eigen::Matrix3d steep = AxisAngleRotation(Eigen::Vector3d::UnitY(), -0.5);
  EXPECT_EQ(LevelClosingAxis(steep, table, 0.35), steep);
}

// A lying 2.5 cm thick handle: only levelled, nearly top-down grasps keep the open fingers above
// the table.
TEST(SampleGrasps, LyingHandleGetsTopDownGrasps) {
  const GripperModel gripper = Panda();
  std::vector<Eigen::Vector3f> points;
  for (float x = -0.1f; x <= 0.1f; x += 0.004f) {
    for (float y = -0.0125f; y <= 0.0125f + 1e-6f; y += 0.0025f) {
      for (float z = 0.0f; z <= 0.025f + 1e-6f; z += 0.0025f) {
        if (std::abs(y) > 0.012f || z > 0.024f) points.emplace_back(x, y, z);  // no bottom face
      }
    }
  }
  Scene table;  // the object frame's z = 0 on the table
  SamplerScene scene;
  scene.table_obj = TableInObjectFrame(table);
  for (const char* name : {"gpd", "antipodal"}) {
    SamplerOptions options;
    options.sampler = name;
    options.count = 20;
    options.threads = 2;
    SamplerCounts counts;
    const std::vector<Eigen::Matrix4d> grasps =
        SampleGrasps(points, gripper, options, 2, "handle_000", scene, &counts);
    // The antipodal sampler grasps a pair at its own height, and the pairs low on the handle have
    // no roll that keeps the fingers above the table; GPD's hand search stops at the table.
    EXPECT_GE(grasps.size(), std::string(name) == "gpd" ? 20u : 10u)
        << name << ": " << counts.Summary();
    for (const Eigen::Matrix4d& T : grasps) EXPECT_LT(T(2, 2), -0.8) << name;  // approach down
  }
}

}  // namespace
}  // namespace gf
