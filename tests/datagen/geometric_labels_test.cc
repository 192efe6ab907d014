#include "datagen/geometric_labels.h"

#include "test_objects.h"
#include <gtest/gtest.h>

namespace gf {
namespace {

TEST(LabelGeometry, CentredGraspOnANarrowBoxIsACandidate) {
  const GripperModel panda = testing::Panda();
  const MeshQuery box(testing::MakeBox({0.04, 0.04, 0.1}));
  EXPECT_EQ(LabelGeometry(box, panda, testing::TopDownGrasp(panda, {0, 0, 0.03})),
            GeometricLabel::kCandidate);
}

TEST(LabelGeometry, ObjectWiderThanTheOpeningCollides) {
  const GripperModel panda = testing::Panda();
  const MeshQuery box(testing::MakeBox({0.10, 0.04, 0.1}));
  EXPECT_EQ(LabelGeometry(box, panda, testing::TopDownGrasp(panda, {0, 0, 0.03})),
            GeometricLabel::kCollision);
  // Too deep: the palm hits the top of a narrow box.
  const MeshQuery narrow(testing::MakeBox({0.04, 0.04, 0.1}));
  EXPECT_EQ(LabelGeometry(narrow, panda, testing::TopDownGrasp(panda, {0, 0, -0.02})),
            GeometricLabel::kCollision);
}

TEST(LabelGeometry, GraspBesideTheObjectIsEmpty) {
  const GripperModel panda = testing::Panda();
  const MeshQuery box(testing::MakeBox({0.04, 0.04, 0.1}));
  // 10 cm to the side along y: the fingers (21 mm wide) and the palm (63 mm deep in y) clear it.
  EXPECT_EQ(LabelGeometry(box, panda, testing::TopDownGrasp(panda, {0, 0.1, 0.03})),
            GeometricLabel::kEmpty);
  // Far above the box.
  EXPECT_EQ(LabelGeometry(box, panda, testing::TopDownGrasp(panda, {0, 0, 0.3})),
            GeometricLabel::kEmpty);
}

TEST(LabelGeometry, ThinPlateBetweenTheFingersIsACandidate) {
  const GripperModel panda = testing::Panda();
  const MeshQuery plate(testing::MakeBox({0.004, 0.1, 0.1}));
  EXPECT_EQ(LabelGeometry(plate, panda, testing::TopDownGrasp(panda, {0, 0, 0.03})),
            GeometricLabel::kCandidate);
}

}  // namespace
}  // namespace gf
