#include "evaluate/grasp_judge.h"

#include "core/errors.h"
#include "core/mesh_io.h"
#include "core/rng.h"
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

// The two-part object in a fresh folder of its own, and judges of it.
struct JudgeSetup {
  explicit JudgeSetup(const std::string& name) : dir(::testing::TempDir() + "/" + name) {
    fs::remove_all(dir);
    record = WriteTwoPartObject(dir);
    labeler.threads = 2;
  }
  GraspJudge Make(const GraspJudgeOptions& options = {}, const std::string& part = "") const {
    return GraspJudge(record, dir, panda, labeler, ExecutionOptions{}, options, part);
  }
  std::string dir;
  ObjectRecord record;
  GripperModel panda = testing::Panda();
  ObjectLabelerOptions labeler;
};

TEST(GraspJudge, JudgesStabilityExecutionAndTheAvoidedPart) {
  const JudgeSetup setup("grasp_judge_test");
  const GripperModel& panda = setup.panda;
  GraspJudge judge = setup.Make({}, "handle");
  EXPECT_TRUE(judge.has_avoid_part());
  judge.Place(TableScene(0.5));

  const Eigen::Matrix4d on_head = testing::TopDownGrasp(panda, {0.1, 0, 0.025});
  const Eigen::Matrix4d on_handle = testing::TopDownGrasp(panda, {-0.08, 0, 0.015});
  // Rotated so the fingers close across the bar (along y), as a person would hold it.
  Eigen::Matrix4d across_handle = on_handle;
  across_handle.topLeftCorner<3, 3>() =
      on_handle.topLeftCorner<3, 3>() *
      Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).matrix();
  const std::vector<GraspOutcome> outcomes = judge.Judge({on_head, across_handle});
  ASSERT_EQ(outcomes.size(), 2u);
  EXPECT_TRUE(outcomes[0].held);
  EXPECT_TRUE(outcomes[0].Stable());
  EXPECT_EQ(outcomes[0].hold_fraction, 1.0);  // all 5 jittered trials hold
  EXPECT_TRUE(outcomes[0].held_second);
  EXPECT_TRUE(outcomes[0].executable) << JudgeVerdictName(outcomes[0].verdict);
  EXPECT_TRUE(outcomes[0].e_executable);  // E agrees here
  EXPECT_GE(outcomes[0].manipulability, 0.04);
  EXPECT_TRUE(outcomes[0].away_from_part);
  EXPECT_TRUE(outcomes[0].HandoverSuccess());
  EXPECT_TRUE(outcomes[1].Stable());
  EXPECT_FALSE(outcomes[1].away_from_part);
  EXPECT_FALSE(outcomes[1].HandoverSuccess());

  // The same object 2 m away from the robot: out of reach, said when it is placed.
  GraspJudge far = setup.Make();
  EXPECT_FALSE(far.has_avoid_part());
  try {
    far.Place(TableScene(2.0));
    FAIL() << "placed out of reach";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("twopart: scene"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot reach"), std::string::npos) << e.what();
  }

  // A grasp from below enters the table.
  Eigen::Matrix4d from_below = on_head;
  from_below.topLeftCorner<3, 3>() =
      on_head.topLeftCorner<3, 3>() * Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).matrix();
  from_below.topRightCorner<3, 1>() =
      Eigen::Vector3d(0.1, 0, 0.025) - panda.tcp_depth * from_below.block<3, 1>(0, 2);
  const GraspOutcome below = judge.Judge({from_below})[0];
  EXPECT_FALSE(below.executable);
  EXPECT_FALSE(below.e_executable);
  // Whatever its trial says, a grasp with the hand in the table is not stable.
  EXPECT_TRUE(below.hand_in_table);
  EXPECT_FALSE(below.Stable());
}

// With the observed cloud, E's verdict beside the judge's is that of the flow's E: a point where a
// finger passes on the way in from the pre-grasp makes E say no; the judge (its own mesh test) and
// E without the cloud are unchanged.
TEST(GraspJudge, EVerdictSeesTheCloudTheFlowSees) {
  const JudgeSetup setup("grasp_judge_test_cloud");
  const GripperModel& panda = setup.panda;
  GraspJudgeOptions options;
  options.self_agreement = false;
  const Eigen::Matrix4d on_head = testing::TopDownGrasp(panda, {0.1, 0, 0.025});
  // The first finger box's centre, 5 cm back along the approach (the grasp frame's −z).
  OrientedBox finger;
  for (const OrientedBox& box : panda.CollisionBoxes(panda.max_opening)) {
    if (std::abs(box.center.x()) > std::abs(finger.center.x())) finger = box;
  }
  const Eigen::Vector3d p_grasp = finger.center - Eigen::Vector3d(0, 0, 0.05);
  const Eigen::Vector3d p_obj =
      on_head.topLeftCorner<3, 3>() * p_grasp + on_head.topRightCorner<3, 1>();
  GraspJudge plain = setup.Make(options);
  plain.Place(TableScene(0.5));
  GraspJudge seeing = setup.Make(options);
  seeing.Place(TableScene(0.5), {p_obj.cast<float>()});
  const GraspOutcome without = plain.Judge({on_head})[0];
  const GraspOutcome with = seeing.Judge({on_head})[0];
  EXPECT_TRUE(without.e_executable);
  EXPECT_FALSE(with.e_executable);
  EXPECT_EQ(with.executable, without.executable);
  EXPECT_EQ(with.held, without.held);
}

TEST(GraspJudge, VotesOverJitteredTrials) {
  const JudgeSetup setup("grasp_judge_test_vote");
  const GripperModel& panda = setup.panda;
  GraspJudge judge = setup.Make();
  judge.Place(TableScene(0.5));
  // Fingers 2.5 cm beside the head (it spans y -0.02..0.02): no trial holds it...
  const Eigen::Matrix4d off = testing::TopDownGrasp(panda, {0.1, 0.045, 0.025});
  // ... and one on the head: all hold.
  const Eigen::Matrix4d on = testing::TopDownGrasp(panda, {0.1, 0.0, 0.025});
  const std::vector<GraspOutcome> outcomes = judge.Judge({off, on});
  EXPECT_EQ(outcomes[0].hold_fraction, 0.0);
  EXPECT_FALSE(outcomes[0].held);
  EXPECT_EQ(outcomes[1].hold_fraction, 1.0);
  // The same grasps, judged again, in the other order: the same votes.
  const std::vector<GraspOutcome> again = judge.Judge({on, off});
  EXPECT_EQ(again[0].hold_fraction, outcomes[1].hold_fraction);
  EXPECT_EQ(again[1].hold_fraction, outcomes[0].hold_fraction);
}

TEST(GraspJudgeOptions, AnEvenVoteIsRefused) {
  GraspJudgeOptions options;
  for (const int votes : {1, 3, 5, 9}) {
    options.votes = votes;
    EXPECT_NO_THROW(options.Check()) << votes;
  }
  for (const int votes : {0, 2, 4, -1}) {
    options.votes = votes;
    EXPECT_THROW(options.Check(), OptionError) << votes;  // a tie has no majority
  }
}

TEST(JitterGrasp, MovesAndTurnsByTheGivenAmountsAboutTheTcp) {
  const GripperModel panda = testing::Panda();
  const Eigen::Matrix4d grasp = testing::TopDownGrasp(panda, {0.1, 0.0, 0.025});
  Rng rng(7);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Matrix4d j = JitterGrasp(grasp, 0.0005, 0.5 * kPi / 180, panda.tcp_depth, &rng);
    const Eigen::Vector3d tcp =
        grasp.topRightCorner<3, 1>() + panda.tcp_depth * grasp.block<3, 1>(0, 2);
    const Eigen::Vector3d moved = j.topRightCorner<3, 1>() + panda.tcp_depth * j.block<3, 1>(0, 2);
    EXPECT_NEAR((moved - tcp).norm(), 0.0005, 1e-12);
    const Eigen::AngleAxisd turn(
        Eigen::Matrix3d(j.topLeftCorner<3, 3>() * grasp.topLeftCorner<3, 3>().transpose()));
    EXPECT_NEAR(turn.angle(), 0.5 * kPi / 180, 1e-9);
  }
}

TEST(GraspJudge, RejectsAnUnknownPart) {
  const JudgeSetup setup("grasp_judge_test_part");
  EXPECT_THROW(setup.Make({}, "blade"), InputError);
}

}  // namespace
}  // namespace gf
