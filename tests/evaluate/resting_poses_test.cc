#include "evaluate/resting_poses.h"

#include "datagen/test_objects.h"

#include <gtest/gtest.h>

namespace gf {
namespace {

TEST(StableRestingPoses, AFlatBoxLiesMostOftenOnItsLargestFaces) {
  const TriangleMesh box = testing::MakeBox({0.12, 0.06, 0.02}, {0.01, 0.0, 0.03});
  EXPECT_TRUE(VolumeCentroid(box).isApprox(Eigen::Vector3d(0.01, 0.0, 0.03), 1e-9));
  const std::vector<RestingPose> poses = StableRestingPoses(box);
  ASSERT_EQ(poses.size(), 6u);  // every face of a box is stable
  double total = 0.0;
  for (const RestingPose& p : poses) {
    total += p.probability;
    // The face turned to face down.
    EXPECT_TRUE((p.R_rest_obj * p.normal_obj).isApprox(-Eigen::Vector3d::UnitZ(), 1e-9));
  }
  EXPECT_NEAR(total, 1.0, 1e-12);
  EXPECT_NEAR(std::abs(poses[0].normal_obj.z()), 1.0, 1e-9);  // the 12 × 6 cm faces first
  EXPECT_NEAR(std::abs(poses[1].normal_obj.z()), 1.0, 1e-9);
  EXPECT_GT(poses[0].probability + poses[1].probability, 0.5);
  EXPECT_LT(poses[5].probability, 0.1);  // the 6 × 2 cm ends
}

TEST(StableRestingPoses, AnOverhangTipsOver) {
  // An L: a 10 cm bar with a 2 cm post at one end. Standing on the post's end, the centre of mass
  // is far outside it, so that face is not a resting pose; lying on the bar's long side is.
  TriangleMesh shape;
  AppendMesh(testing::MakeBox({0.1, 0.02, 0.02}, {0.05, 0, 0.01}), "", &shape);
  AppendMesh(testing::MakeBox({0.02, 0.02, 0.06}, {0.01, 0, 0.05}), "", &shape);
  for (const RestingPose& p : StableRestingPoses(shape)) {
    EXPECT_LT(p.normal_obj.z(), 0.99) << "standing on the post's top end";
  }
  EXPECT_THROW(StableRestingPoses(TriangleMesh{}), std::invalid_argument);
}

}  // namespace
}  // namespace gf
