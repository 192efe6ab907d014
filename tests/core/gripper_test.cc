#include "core/gripper.h"

#include "core/json_utils.h"
#include "core/transform.h"

#include "common/mutations.h"
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace gf {
namespace {

std::string GripperFile(const std::string& name) {
  return std::string(GF_SOURCE_DIR) + "/configs/grippers/" + name + ".json";
}

class ShippedGripper : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedGripper, LoadsAndIsConsistent) {
  const GripperModel g = LoadGripper(GripperFile(GetParam()));
  EXPECT_EQ(g.name, GetParam());
  ASSERT_EQ(g.control_points.size(), 6u);
  // The closing volume lies between the open fingers' inner faces, in front of the palm.
  const std::vector<OrientedBox> pads = g.Pads(g.max_opening);
  const double inner_pos = pads[0].center.x() - 0.5 * pads[0].size.x();
  const double inner_neg = pads[1].center.x() + 0.5 * pads[1].size.x();
  EXPECT_NEAR(inner_pos - inner_neg, g.max_opening, 1e-9);
  EXPECT_LE(0.5 * g.closing_volume.size.x(), inner_pos + 1e-9);
  for (const OrientedBox& palm : g.palm_boxes) {
    const double palm_top = palm.center.z() + 0.5 * palm.size.z();
    EXPECT_GE(g.closing_volume.center.z() - 0.5 * g.closing_volume.size.z(), palm_top - 1e-9);
  }
  EXPECT_LE(g.closing_volume.center.z() + 0.5 * g.closing_volume.size.z(),
            g.fingertip_depth + 1e-9);
  // No finger box pokes into the closing volume at full opening: the volume is free space.
  for (const OrientedBox& box : g.CollisionBoxes(g.max_opening)) {
    for (const Eigen::Vector3d& corner : box.Corners()) {
      EXPECT_FALSE(g.closing_volume.Contains(corner, -1e-6)) << box.name;
    }
  }
  // Control points: two at the origin, then mirror pairs across the y-z plane beside the fingers.
  EXPECT_EQ(g.control_points[0], Eigen::Vector3d::Zero());
  EXPECT_EQ(g.control_points[1], Eigen::Vector3d::Zero());
  for (int i = 2; i < 6; i += 2) {
    EXPECT_NEAR(g.control_points[i].x(), -g.control_points[i + 1].x(), 1e-12);
    EXPECT_GT(std::abs(g.control_points[i].x()), 0.5 * g.max_opening);
  }
}

INSTANTIATE_TEST_SUITE_P(Configs,
                         ShippedGripper,
                         ::testing::Values("franka_panda", "robotiq_2f85"));

TEST(Gripper, PandaMatchesGraspNetAndFrankaRos) {
  const GripperModel g = LoadGripper(GripperFile("franka_panda"));
  EXPECT_DOUBLE_EQ(g.max_opening, 0.08);
  EXPECT_NEAR(g.tcp_depth, 0.1034, 1e-12);
  EXPECT_NEAR(g.fingertip_depth, 0.112, 0.001);
  // 6-DoF GraspNet control points (gripper_control_points/panda.npy rows used by the evaluator).
  EXPECT_LT((g.control_points[2] - Eigen::Vector3d(0.052687, -0.00006, 0.075273)).norm(), 1e-9);
  EXPECT_LT((g.control_points[5] - Eigen::Vector3d(-0.052687, 0.00006, 0.105273)).norm(), 1e-9);
  // franka_ros panda_hand closes along y: the grasp frame's closing axis x is −y of the hand.
  const Eigen::Vector3d closing_in_hand =
      g.T_armhand_grasp.topLeftCorner<3, 3>() * Eigen::Vector3d::UnitX();
  EXPECT_LT((closing_in_hand - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
  const Eigen::Vector3d approach_in_hand =
      g.T_armhand_grasp.topLeftCorner<3, 3>() * Eigen::Vector3d::UnitZ();
  EXPECT_LT((approach_in_hand - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(Gripper, FingersMoveWithOpening) {
  const GripperModel g = LoadGripper(GripperFile("franka_panda"));
  const std::vector<OrientedBox> open = g.Pads(0.08);
  const std::vector<OrientedBox> half = g.Pads(0.04);
  EXPECT_NEAR(open[0].center.x() - half[0].center.x(), 0.02, 1e-12);
  EXPECT_NEAR(half[1].center.x(), -half[0].center.x(), 1e-12);
  // Clamped to the travel.
  EXPECT_NEAR(g.Pads(0.5)[0].center.x(), open[0].center.x(), 1e-12);
  const std::vector<OrientedBox> boxes = g.CollisionBoxes(0.04);
  EXPECT_EQ(boxes.size(), g.palm_boxes.size() + 2 * g.finger_boxes.size());
}

TEST(Gripper, BadFileNamesFileAndField) {
  const std::string dir = ::testing::TempDir() + "/gripper_test";
  std::filesystem::create_directories(dir);
  nlohmann::json json = ReadJsonFile(GripperFile("franka_panda"));
  json["max_opening"] = "wide";
  const std::string bad = dir + "/bad.json";
  std::ofstream(bad) << json.dump();
  try {
    LoadGripper(bad);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("max_opening"), std::string::npos);
  }
  json = ReadJsonFile(GripperFile("franka_panda"));
  json["max_openin"] = 0.1;  // misspelt key
  std::ofstream(bad) << json.dump();
  EXPECT_THROW(LoadGripper(bad), InputError);
  json = ReadJsonFile(GripperFile("franka_panda"));
  json["pad"]["center"][0] = 0.06;  // pad face no longer at max_opening / 2
  std::ofstream(bad) << json.dump();
  EXPECT_THROW(LoadGripper(bad), InputError);
  EXPECT_THROW(LoadGripper(dir + "/missing.json"), InputError);
}

TEST(Gripper, ResolveGripperPath) {
  EXPECT_EQ(ResolveGripperPath("/x/y.json"), "/x/y.json");
  EXPECT_NE(ResolveGripperPath("franka_panda").find("grippers/franka_panda.json"),
            std::string::npos);
}

// Mutated gripper files (issue 19): a gripper or an error naming the file, never a crash.
TEST(Gripper, MutatedFilesEndInAGripperOrAClearError) {
  const std::string path = ::testing::TempDir() + "/gripper_mutated.json";
  const testing::MutationTally tally = testing::RunMutations(
      GripperFile("franka_panda"), path, 300, [](const std::string& p) { LoadGripper(p); });
  EXPECT_GT(tally.refused, 100);
}

}  // namespace
}  // namespace gf
