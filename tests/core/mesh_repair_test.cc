#include "core/mesh_repair.h"

#include "common/test_meshes.h"
#include <gtest/gtest.h>

namespace gf {
namespace {

// A box as an STL exporter writes it: every triangle with its own three vertices.
TriangleMesh Unweld(const TriangleMesh& mesh) {
  TriangleMesh soup;
  soup.part_names = mesh.part_names;
  soup.face_parts = mesh.face_parts;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const int base = static_cast<int>(soup.vertices.size());
    for (int k = 0; k < 3; ++k)
      soup.vertices.push_back(mesh.vertices[f[k]] + Eigen::Vector3d::Constant(1e-9 * k));
    soup.faces.emplace_back(base, base + 1, base + 2);
  }
  return soup;
}

TEST(RepairMesh, WeldsATriangleSoupIntoAWatertightMesh) {
  const TriangleMesh soup = Unweld(testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1)));
  EXPECT_FALSE(ComputeTopology(soup).IsWatertight());
  MeshRepairReport report;
  const TriangleMesh repaired = RepairMesh(soup, MeshRepairOptions(), &report);
  EXPECT_TRUE(report.topology.IsWatertight()) << report.Summary();
  EXPECT_EQ(repaired.NumVertices(), 8u);
  EXPECT_EQ(report.merged_vertices, 36 - 8);
  EXPECT_NEAR(ComputeMassProperties(repaired).volume, 0.001, 1e-9);
}

TEST(RepairMesh, FixesFlippedFacesAndInsideOutMeshes) {
  TriangleMesh box = testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1));
  std::swap(box.faces[3][1], box.faces[3][2]);
  std::swap(box.faces[7][1], box.faces[7][2]);
  MeshRepairReport report;
  TriangleMesh repaired = RepairMesh(box, MeshRepairOptions(), &report);
  EXPECT_TRUE(report.topology.IsWatertight()) << report.Summary();
  EXPECT_TRUE(report.reversed_orientation);
  EXPECT_NEAR(ComputeMassProperties(repaired).volume, 0.001, 1e-12);

  TriangleMesh inside_out = testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1));
  for (Eigen::Vector3i& f : inside_out.faces) std::swap(f[1], f[2]);
  repaired = RepairMesh(inside_out, MeshRepairOptions(), &report);
  EXPECT_TRUE(report.reversed_orientation);
  EXPECT_NEAR(ComputeMassProperties(repaired).volume, 0.001, 1e-12);
}

TEST(RepairMesh, DropsDegenerateAndDuplicateFacesKeepingLabels) {
  TriangleMesh box;
  AppendMesh(testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1)), "body", &box);
  box.faces.emplace_back(0, 0, 1);  // repeated vertex
  box.face_parts.push_back(0);
  box.faces.push_back(box.faces[2]);  // duplicate
  box.face_parts.push_back(0);
  box.face_parts[5] = box.AddPart("lid");
  MeshRepairReport report;
  const TriangleMesh repaired = RepairMesh(box, MeshRepairOptions(), &report);
  EXPECT_EQ(report.removed_degenerate_faces, 1);
  EXPECT_EQ(report.removed_duplicate_faces, 1);
  ASSERT_EQ(repaired.NumFaces(), 12u);
  EXPECT_TRUE(report.topology.IsWatertight());
  EXPECT_EQ(repaired.part_names, box.part_names);
  int lid_faces = 0;
  for (int p : repaired.face_parts) lid_faces += p == 1;
  EXPECT_EQ(lid_faces, 1);
}

TEST(RepairMesh, OpenMeshStaysOpenAndSaysSo) {
  TriangleMesh box = testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1));
  box.faces.resize(10);
  MeshRepairReport report;
  RepairMesh(box, MeshRepairOptions(), &report);
  EXPECT_FALSE(report.topology.IsWatertight());
  EXPECT_GT(report.topology.boundary_edges, 0);
  EXPECT_NE(report.Summary().find("NOT watertight"), std::string::npos);
}

}  // namespace
}  // namespace gf
