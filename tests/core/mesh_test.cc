#include "core/mesh.h"

#include "common/test_meshes.h"
#include <gtest/gtest.h>

namespace gf {
namespace {

TEST(Mesh, BoxMassProperties) {
  const TriangleMesh box =
      testing::MakeBox(Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(1, 2, 3));
  const MassProperties p = ComputeMassProperties(box);
  EXPECT_NEAR(p.volume, 0.006, 1e-15);
  EXPECT_NEAR(p.surface_area, 2 * (0.02 + 0.03 + 0.06), 1e-14);
  EXPECT_LT((p.centroid - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  // Solid box: I_xx = V (b² + c²) / 12 for unit density.
  EXPECT_NEAR(p.inertia_unit_density(0, 0), 0.006 * (0.04 + 0.09) / 12, 1e-15);
  EXPECT_NEAR(p.inertia_unit_density(1, 1), 0.006 * (0.01 + 0.09) / 12, 1e-15);
  EXPECT_NEAR(p.inertia_unit_density(2, 2), 0.006 * (0.01 + 0.04) / 12, 1e-15);
  EXPECT_NEAR(p.inertia_unit_density(0, 1), 0.0, 1e-15);
  EXPECT_LT((p.Extent() - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 1e-12);
  EXPECT_TRUE(ComputeTopology(box).IsWatertight());
}

TEST(Mesh, TopologyFindsHolesFlipsAndDegenerates) {
  TriangleMesh box = testing::MakeBox(Eigen::Vector3d(1, 1, 1));
  TriangleMesh open = box;
  open.faces.pop_back();
  EXPECT_EQ(ComputeTopology(open).boundary_edges, 3);
  EXPECT_FALSE(ComputeTopology(open).IsWatertight());
  TriangleMesh flipped = box;
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  EXPECT_EQ(ComputeTopology(flipped).misoriented_edges, 3);
  TriangleMesh degenerate = box;
  degenerate.faces.emplace_back(0, 0, 1);
  EXPECT_EQ(ComputeTopology(degenerate).degenerate_faces, 1);
  TriangleMesh fin = box;
  fin.vertices.emplace_back(5, 5, 5);
  fin.faces.emplace_back(box.faces[0][0], box.faces[0][1], 8);
  EXPECT_EQ(ComputeTopology(fin).nonmanifold_edges, 1);
}

TEST(Mesh, InsideOutMeshHasNegativeVolume) {
  TriangleMesh box = testing::MakeBox(Eigen::Vector3d(1, 1, 1));
  for (Eigen::Vector3i& f : box.faces) std::swap(f[1], f[2]);
  EXPECT_NEAR(ComputeMassProperties(box).volume, -1.0, 1e-12);
}

TEST(Mesh, AppendKeepsLabelsAndIndices) {
  TriangleMesh a = testing::MakeBox(Eigen::Vector3d(1, 1, 1));
  TriangleMesh combined;
  AppendMesh(a, "body", &combined);
  TriangleMesh b = testing::MakeBox(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(3, 0, 0));
  AppendMesh(b, "handle", &combined);
  AppendMesh(b, "handle", &combined);
  ASSERT_EQ(combined.part_names, (std::vector<std::string>{"body", "handle"}));
  EXPECT_EQ(combined.NumFaces(), 36u);
  EXPECT_EQ(combined.face_parts.front(), 0);
  EXPECT_EQ(combined.face_parts.back(), 1);
  EXPECT_EQ(combined.faces.back().maxCoeff(), 23);
  TriangleMesh unlabelled;
  EXPECT_THROW(AppendMesh(a, "", &combined), std::invalid_argument);
  AppendMesh(a, "", &unlabelled);
  EXPECT_FALSE(unlabelled.HasParts());
}

TEST(Mesh, TransformMoveCentroidAndRejectsMirror) {
  TriangleMesh box = testing::MakeBox(Eigen::Vector3d(1, 1, 1));
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 2);
  TransformMesh(T, &box);
  EXPECT_NEAR(ComputeMassProperties(box).centroid.z(), 2.0, 1e-12);
  Eigen::Affine3d mirror = Eigen::Affine3d::Identity();
  mirror.linear()(0, 0) = -1;
  EXPECT_THROW(TransformMesh(mirror, &box), std::invalid_argument);
}

}  // namespace
}  // namespace gf
