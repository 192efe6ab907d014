#include "evaluate/grasp_judge.h"

#include "core/errors.h"
#include "core/mesh_io.h"
#include "core/transform.h"
#include "datagen/test_objects.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace gf {
namespace {
namespace fs = std::filesystem;

// A "hammer" of two boxes 15 cm apart along x, resting on z = 0: part "head" (4 cm cube at
// x = +0.1) and part "handle" (a 3 cm square bar at x = −0.05), written as an object set.
ObjectRecord WriteTwoPartObject(const std::string& dir) {
  TriangleMesh mesh;
  AppendMesh(testing::MakeBox({0.04, 0.04, 0.04}, {0.1, 0, 0.02}), "head", &mesh);
  AppendMesh(testing::MakeBox({0.1, 0.03, 0.03}, {-0.05, 0, 0.015}), "handle", &mesh);
  fs::create_directories(dir + "/meshes");
  WriteObjectPly(dir + "/meshes/twopart.ply", mesh);
  ObjectRecord record;
  record.id = "twopart";
  record.category = "hammer";
  record.mesh = "meshes/twopart.ply";
  return record;
}

Scene TableScene(double x) {
  Scene scene = LoadScene(ResolveScenePath("panda_table"));
  scene.T_world_obj(0, 3) = x;
  scene.T_world_obj(2, 3) = scene.table_height;  // the object's frame rests on the table
  return scene;
}

TEST(GraspJudge, JudgesStabilityExecutionAndTheAvoidedPart) {
  const std::string dir = ::testing::TempDir() + "/grasp_judge_test";
  fs::remove_all(dir);
  const ObjectRecord record = WriteTwoPartObject(dir);
  const GripperModel panda = testing::Panda();
  ObjectLabelerOptions labeler;
  labeler.threads = 2;
  GraspJudge judge(record, dir, panda, labeler, TableScene(0.5), ExecutionOptions{}, "handle");
  EXPECT_TRUE(judge.has_avoid_part());

  const Eigen::Matrix4d on_head = testing::TopDownGrasp(panda, {0.1, 0, 0.025});
  const Eigen::Matrix4d on_handle = testing::TopDownGrasp(panda, {-0.08, 0, 0.015});
  // Rotated so the fingers close across the bar (along y), as a person would hold it.
  Eigen::Matrix4d across_handle = on_handle;
  across_handle.topLeftCorner<3, 3>() =
      on_handle.topLeftCorner<3, 3>() *
      Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).matrix();
  const std::vector<GraspOutcome> outcomes = judge.Judge({on_head, across_handle});
  ASSERT_EQ(outcomes.size(), 2u);
  EXPECT_TRUE(outcomes[0].stable);
  EXPECT_TRUE(outcomes[0].executable) << outcomes[0].manipulability;
  EXPECT_GE(outcomes[0].manipulability, 0.04);
  EXPECT_TRUE(outcomes[0].away_from_part);
  EXPECT_TRUE(outcomes[0].HandoverSuccess());
  EXPECT_TRUE(outcomes[1].stable);
  EXPECT_FALSE(outcomes[1].away_from_part);
  EXPECT_FALSE(outcomes[1].HandoverSuccess());

  // The same object 2 m away from the robot: out of reach.
  GraspJudge far(record, dir, panda, labeler, TableScene(2.0), ExecutionOptions{}, "");
  EXPECT_FALSE(far.has_avoid_part());
  const GraspOutcome unreachable = far.Judge({on_head})[0];
  EXPECT_TRUE(unreachable.stable);
  EXPECT_FALSE(unreachable.executable);
  EXPECT_TRUE(unreachable.away_from_part);  // nothing to avoid
  EXPECT_FALSE(unreachable.Success());

  // A grasp from below enters the table.
  Eigen::Matrix4d from_below = on_head;
  from_below.topLeftCorner<3, 3>() =
      on_head.topLeftCorner<3, 3>() * Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).matrix();
  from_below.topRightCorner<3, 1>() =
      Eigen::Vector3d(0.1, 0, 0.025) - panda.tcp_depth * from_below.block<3, 1>(0, 2);
  EXPECT_FALSE(judge.Judge({from_below})[0].executable);
}

TEST(GraspJudge, RejectsAnUnknownPart) {
  const std::string dir = ::testing::TempDir() + "/grasp_judge_test_part";
  fs::remove_all(dir);
  const ObjectRecord record = WriteTwoPartObject(dir);
  EXPECT_THROW(GraspJudge(record,
                          dir,
                          testing::Panda(),
                          ObjectLabelerOptions{},
                          TableScene(0.5),
                          ExecutionOptions{},
                          "blade"),
               InputError);
}

}  // namespace
}  // namespace gf
