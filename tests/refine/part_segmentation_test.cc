#include "refine/part_segmentation.h"

#include "datasets/procedural.h"

#include <gtest/gtest.h>

namespace gf {
namespace {

struct Case {
  const char* category;
  const char* rule;
};

class SdfSegmentationTest : public ::testing::TestWithParam<Case> {};

// CGAL's SDF segmentation of the unlabelled procedural mesh finds the part the generator labelled
// "handle": most of what it calls the handle is the handle, and it covers most of it.
TEST_P(SdfSegmentationTest, FindsTheHandleOnAnUnlabelledMesh) {
  ProceduralObjectOptions small;  // coarser meshes keep the test fast
  small.angular_segments = 24;
  small.curve_segments = 8;
  const TriangleMesh truth =
      GenerateProceduralObject(ParseObjectCategory(GetParam().category), 4, small).mesh;
  const int handle_part = truth.PartIndex("handle");
  ASSERT_GE(handle_part, 0);
  TriangleMesh mesh = truth;
  mesh.face_parts.clear();
  mesh.part_names.clear();
  SdfSegmentationOptions options;
  options.handle_rule = GetParam().rule;
  const SdfSegmentation segmentation = SegmentMeshBySdf(mesh, options);
  ASSERT_GE(segmentation.handle, 0);
  ASSERT_GE(segmentation.segment_area.size(), 2u);
  double handle_area = 0.0, overlap = 0.0, true_area = 0.0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const double a = FaceArea(mesh, static_cast<int>(f));
    const bool predicted = segmentation.face_segment[f] == segmentation.handle;
    const bool actual = truth.face_parts[f] == handle_part;
    handle_area += predicted ? a : 0.0;
    true_area += actual ? a : 0.0;
    overlap += predicted && actual ? a : 0.0;
  }
  EXPECT_GT(overlap / handle_area, 0.7);
  EXPECT_GT(overlap / true_area, 0.5);
  // The other rule picks another part: the choice matters and the test can fail.
  options.handle_rule = std::string(GetParam().rule) == "thinnest" ? "thickest" : "thinnest";
  EXPECT_NE(SegmentMeshBySdf(mesh, options).handle, segmentation.handle);

  ApplySegmentation(segmentation, &mesh);
  EXPECT_NE(mesh.PartIndex("handle"), -1);
  // Points take the label of their closest face.
  std::vector<Eigen::Vector3f> points;
  std::vector<int> expected;
  for (size_t f = 0; f < mesh.faces.size(); f += 7) {
    const Eigen::Vector3i& face = mesh.faces[f];
    const Eigen::Vector3d c =
        (mesh.vertices[face[0]] + mesh.vertices[face[1]] + mesh.vertices[face[2]]) / 3.0;
    points.push_back(c.cast<float>());
    expected.push_back(mesh.face_parts[f]);
  }
  const std::vector<int32_t> labels = LabelPointsFromMesh(mesh, points);
  int agree = 0;
  for (size_t i = 0; i < labels.size(); ++i) agree += labels[i] == expected[i];
  EXPECT_GT(agree, static_cast<int>(0.97 * labels.size()));
}

INSTANTIATE_TEST_SUITE_P(Procedural,
                         SdfSegmentationTest,
                         ::testing::Values(Case{"hammer", "thinnest"},
                                           Case{"spatula", "thickest"},
                                           Case{"mug", "thickest"}));

}  // namespace
}  // namespace gf
