#include "evaluate/execution_judge.h"

#include "core/parallel.h"
#include "core/rng.h"
#include "core/transform.h"
#include "datagen/test_objects.h"

#include <gtest/gtest.h>

namespace gf {
namespace {

// A box `size` resting on the table at (x, 0) in front of the robot (the object frame's origin at
// the box's bottom centre).
struct TableSetup {
  Scene scene;
  TriangleMesh mesh;
};
TableSetup BoxOnTable(const Eigen::Vector3d& size, double x) {
  TableSetup s;
  s.scene = LoadScene(ResolveScenePath("panda_table"));
  s.scene.T_world_obj = Eigen::Matrix4d::Identity();
  s.scene.T_world_obj(0, 3) = x;
  s.mesh = testing::MakeBox(size, {0, 0, size.z() / 2});
  return s;
}

TEST(ExecutionJudge, ExecutesATopDownGraspInFrontOfTheRobot) {
  const TableSetup s = BoxOnTable({0.04, 0.04, 0.1}, 0.5);
  const ExecutionJudge judge(s.scene, s.mesh, ExecutionJudgeOptions{});
  const Eigen::Matrix4d grasp = testing::TopDownGrasp(testing::Panda(), {0, 0, 0.085});
  const ExecutionJudgement j = judge.Judge(grasp);
  EXPECT_TRUE(j.executable) << JudgeVerdictName(j.verdict);
  EXPECT_EQ(j.verdict, JudgeVerdict::kExecutable);
  EXPECT_EQ(j.contact, "");
  EXPECT_GT(j.manipulability, 0.01);
  // The same grasp gets the same verdict again (seeds keyed by the pose).
  EXPECT_EQ(judge.Judge(grasp).manipulability, j.manipulability);
  EXPECT_TRUE(judge.Reaches({0.5, 0, 0.15}));
}

TEST(ExecutionJudge, FindsTheReasonAGraspFails) {
  const TableSetup s = BoxOnTable({0.06, 0.04, 0.1}, 0.5);
  const ExecutionJudge judge(s.scene, s.mesh, ExecutionJudgeOptions{});
  const GripperModel panda = testing::Panda();
  // 2 m away: beyond the arm.
  TableSetup far = BoxOnTable({0.04, 0.04, 0.1}, 2.0);
  const ExecutionJudge far_judge(far.scene, far.mesh, ExecutionJudgeOptions{});
  EXPECT_EQ(far_judge.Judge(testing::TopDownGrasp(panda, {0, 0, 0.085})).verdict,
            JudgeVerdict::kNoIk);
  EXPECT_FALSE(far_judge.Reaches({2.0, 0, 0.15}));

  // From below the table: no arm shape reaches up from under it.
  Eigen::Matrix4d from_below = testing::TopDownGrasp(panda, {0, 0, 0.02});
  from_below.topLeftCorner<3, 3>() =
      from_below.topLeftCorner<3, 3>() * Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).matrix();
  from_below.topRightCorner<3, 1>() =
      Eigen::Vector3d(0, 0, 0.02) - panda.tcp_depth * from_below.block<3, 1>(0, 2);
  const ExecutionJudgement below = judge.Judge(from_below);
  EXPECT_FALSE(below.executable);

  // Top-down on a 1 cm slab with the pads' centre 5 mm up: the fingertips (8.8 mm below the pads'
  // centre) are 3.8 mm into the table, deeper than the 2 mm tolerance; at 1 cm up they clear it.
  const TableSetup slab = BoxOnTable({0.04, 0.04, 0.01}, 0.5);
  const ExecutionJudge slab_judge(slab.scene, slab.mesh, ExecutionJudgeOptions{});
  const ExecutionJudgement low = slab_judge.Judge(testing::TopDownGrasp(panda, {0, 0, 0.005}));
  EXPECT_EQ(low.verdict, JudgeVerdict::kGraspCollision) << JudgeVerdictName(low.verdict);
  EXPECT_NE(low.contact.find("panda_hand/finger_"), std::string::npos) << low.contact;
  EXPECT_NE(low.contact.find("vs table"), std::string::npos) << low.contact;
  EXPECT_TRUE(slab_judge.Judge(testing::TopDownGrasp(panda, {0, 0, 0.01})).executable);

  // Top-down at half height of a 10 cm box: the open hand comes down through the box's top.
  const ExecutionJudgement through = judge.Judge(testing::TopDownGrasp(panda, {0, 0, 0.04}));
  EXPECT_FALSE(through.executable);
  EXPECT_EQ(through.verdict, JudgeVerdict::kApproachCollision) << JudgeVerdictName(through.verdict);
}

// The hand against the table alone, with no arm: the slab's fingertip case above, and the same
// grasps 2 m away, where no IK reaches them, get the same answer.
TEST(ExecutionJudge, HandInTableNeedsNoArm) {
  const GripperModel panda = testing::Panda();
  for (const double x : {0.5, 2.0}) {
    const TableSetup slab = BoxOnTable({0.04, 0.04, 0.01}, x);
    const ExecutionJudge judge(slab.scene, slab.mesh, ExecutionJudgeOptions{});
    const std::string low = judge.HandInTable(testing::TopDownGrasp(panda, {0, 0, 0.005}));
    EXPECT_NE(low.find("panda_hand/finger_"), std::string::npos) << x << ": " << low;
    EXPECT_EQ(judge.HandInTable(testing::TopDownGrasp(panda, {0, 0, 0.01})), "") << x;
    // Approaching from below, the palm is under the table.
    Eigen::Matrix4d from_below = testing::TopDownGrasp(panda, {0, 0, 0.02});
    from_below.topLeftCorner<3, 3>() = from_below.topLeftCorner<3, 3>() *
                                       Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).matrix();
    from_below.topRightCorner<3, 1>() =
        Eigen::Vector3d(0, 0, 0.02) - panda.tcp_depth * from_below.block<3, 1>(0, 2);
    EXPECT_NE(judge.HandInTable(from_below), "") << x;
  }
}

// Approaching upwards at 60° from the horizontal, the open hand clears the table at the grasp,
// 15 cm up, but not on its way there: 10 cm back, at the pre-grasp, its palm is in the table.
TEST(ExecutionJudge, HandInTableChecksTheApproach) {
  const GripperModel panda = testing::Panda();
  const TableSetup slab = BoxOnTable({0.04, 0.04, 0.01}, 0.5);
  const Eigen::Vector3d x_closing = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z_approach(0.5, 0.0, std::sqrt(0.75));
  Eigen::Matrix4d upwards = Eigen::Matrix4d::Identity();
  upwards.block<3, 1>(0, 0) = x_closing;
  upwards.block<3, 1>(0, 1) = z_approach.cross(x_closing);
  upwards.block<3, 1>(0, 2) = z_approach;
  upwards.topRightCorner<3, 1>() = Eigen::Vector3d(0, 0, 0.15) - panda.tcp_depth * z_approach;
  ExecutionJudgeOptions short_approach;
  short_approach.pregrasp_distance = 0.001;
  EXPECT_EQ(ExecutionJudge(slab.scene, slab.mesh, short_approach).HandInTable(upwards), "");
  const std::string swept =
      ExecutionJudge(slab.scene, slab.mesh, ExecutionJudgeOptions{}).HandInTable(upwards);
  EXPECT_NE(swept.find("panda_hand/"), std::string::npos) << swept;
}

// KDL's joints memoise their last pose in mutable members, so two threads on one chain get each
// other's poses; the judge gives every call its own copy. The same grasps judged by 4 threads and
// by one must agree to the bit (before the copy, about 1 in 100 verdicts of gf-evaluate changed).
TEST(ExecutionJudge, ThreadsGiveTheSameVerdictsAsOne) {
  const TableSetup s = BoxOnTable({0.05, 0.05, 0.12}, 0.5);
  const ExecutionJudge judge(s.scene, s.mesh, ExecutionJudgeOptions{});
  const GripperModel panda = testing::Panda();
  Rng rng(7, 0);
  std::vector<Eigen::Matrix4d> grasps;
  for (int i = 0; i < 96; ++i) {
    // Grasps around the box's top, tilted up to 144° from top-down: a mix of verdicts.
    Eigen::Matrix4d g = testing::TopDownGrasp(panda, {rng.Uniform(-0.02, 0.02), 0, 0.1});
    const Eigen::Matrix3d tilt =
        (Eigen::AngleAxisd(rng.Uniform(-kPi, kPi), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(rng.Uniform(0, 0.8 * kPi), Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    g.topLeftCorner<3, 3>() = tilt * g.topLeftCorner<3, 3>();
    g.topRightCorner<3, 1>() = Eigen::Vector3d(0, 0, 0.1) - panda.tcp_depth * g.block<3, 1>(0, 2);
    grasps.push_back(g);
  }
  std::vector<ExecutionJudgement> one(grasps.size()), four(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) one[i] = judge.Judge(grasps[i]);
  ParallelFor(grasps.size(), 4, [&](size_t i, int) { four[i] = judge.Judge(grasps[i]); });
  int executable = 0;
  for (size_t i = 0; i < grasps.size(); ++i) {
    EXPECT_EQ(four[i].verdict, one[i].verdict) << i;
    EXPECT_EQ(four[i].manipulability, one[i].manipulability) << i;
    EXPECT_EQ(four[i].contact, one[i].contact) << i;
    executable += one[i].executable;
  }
  EXPECT_GT(executable, 0);
  EXPECT_LT(executable, static_cast<int>(grasps.size()));
}

}  // namespace
}  // namespace gf
