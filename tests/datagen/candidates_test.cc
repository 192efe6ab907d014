#include "datagen/candidates.h"

#include "core/transform.h"
#include "datagen/geometric_labels.h"

#include "test_objects.h"
#include <gtest/gtest.h>

namespace gf {
namespace {

CandidateOptions SmallCounts() {
  CandidateOptions options;
  options.antipodal_per_object = 300;
  options.random_per_object = 100;
  options.far_per_object = 20;
  return options;
}

TEST(CandidateSampler, StreamIsAPureFunctionOfTheIndex) {
  const GripperModel panda = testing::Panda();
  const MeshQuery box(testing::MakeBox({0.05, 0.03, 0.12}));
  const CandidateSampler sampler(box, panda, SmallCounts(), 5, "box_000");
  ASSERT_EQ(sampler.size(), 420);
  const GraspCandidate late = sampler.Get(333);
  for (int i = 0; i < 10; ++i) sampler.Get(i);
  EXPECT_EQ(sampler.Get(333).T_obj_grasp, late.T_obj_grasp);
  const CandidateSampler again(box, panda, SmallCounts(), 5, "box_000");
  EXPECT_EQ(again.Get(333).T_obj_grasp, late.T_obj_grasp);
  const CandidateSampler other_object(box, panda, SmallCounts(), 5, "box_001");
  EXPECT_NE(other_object.Get(333).T_obj_grasp, late.T_obj_grasp);
  EXPECT_EQ(sampler.Get(0).kind, CandidateKind::kAntipodal);
  EXPECT_EQ(sampler.Get(300).kind, CandidateKind::kRandom);
  EXPECT_EQ(sampler.Get(419).kind, CandidateKind::kFar);
  EXPECT_THROW(sampler.Get(420), std::out_of_range);
}

TEST(CandidateSampler, AntipodalGraspsAreRigidCloseAlongTheThicknessAndOftenSurvive) {
  const GripperModel panda = testing::Panda();
  const MeshQuery box(testing::MakeBox({0.05, 0.03, 0.12}));
  const CandidateSampler sampler(box, panda, SmallCounts(), 1, "box");
  int candidates = 0, collisions = 0, empty = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Matrix4d T = sampler.Get(i).T_obj_grasp;
    ASSERT_TRUE(IsRigidTransform(T, 1e-9));
    // The pads' midpoint line passes through the object: the closing volume is never empty.
    const GeometricLabel label = LabelGeometry(box, panda, T);
    candidates += label == GeometricLabel::kCandidate;
    collisions += label == GeometricLabel::kCollision;
    empty += label == GeometricLabel::kEmpty;
  }
  EXPECT_EQ(empty, 0);
  EXPECT_GT(candidates, 30);  // the 12 cm side is wider than the opening: many collide
  EXPECT_GT(collisions, 30);
}

TEST(CandidateSampler, RandomAndFarCandidates) {
  const GripperModel panda = testing::Panda();
  const MeshQuery box(testing::MakeBox({0.05, 0.03, 0.12}));
  const CandidateSampler sampler(box, panda, SmallCounts(), 2, "box");
  for (int i = 400; i < 420; ++i) {
    EXPECT_EQ(LabelGeometry(box, panda, sampler.Get(i).T_obj_grasp), GeometricLabel::kEmpty) << i;
  }
  int non_empty = 0;
  for (int i = 300; i < 400; ++i) {
    non_empty += LabelGeometry(box, panda, sampler.Get(i).T_obj_grasp) != GeometricLabel::kEmpty;
  }
  EXPECT_GT(non_empty, 5);  // some random poses touch or surround the object
}

TEST(GraspFromClosingAxis, FrameAxesAndDepth) {
  const Eigen::Vector3d center(0.1, 0.2, 0.3), axis(0, 1, 0);
  const Eigen::Matrix4d T = GraspFromClosingAxis(center, axis, 0.7, 0.1);
  EXPECT_LT((T.block<3, 1>(0, 0) - axis).norm(), 1e-12);
  const Eigen::Vector3d tcp = T.topRightCorner<3, 1>() + 0.1 * T.block<3, 1>(0, 2);
  EXPECT_LT((tcp - center).norm(), 1e-12);
  EXPECT_TRUE(IsRigidTransform(T, 1e-12));
}

}  // namespace
}  // namespace gf
