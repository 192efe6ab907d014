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

// Vertices no face uses — a file's spare vertices, or left by dropped faces — are removed before
// orienting (orient_to_bound_a_volume crashed on them: assimp's UglyVertexColors.lwo).
TEST(RepairMesh, IgnoresVerticesNoFaceUses) {
  TriangleMesh box = testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1));
  box.vertices.emplace_back(0.5, 0.5, 0.5);  // used by no face
  box.vertices.emplace_back(0.7, 0.5, 0.5);  // only by a degenerate one, dropped
  box.faces.emplace_back(9, 9, 8);
  std::swap(box.vertices[0], box.vertices[8]);  // the spare vertex first, before the box's
  for (Eigen::Vector3i& f : box.faces) {
    for (int k = 0; k < 3; ++k) f[k] = f[k] == 0 ? 8 : f[k] == 8 ? 0 : f[k];
  }
  MeshRepairReport report;
  const TriangleMesh repaired = RepairMesh(box, MeshRepairOptions(), &report);
  EXPECT_TRUE(report.topology.IsWatertight()) << report.Summary();
  EXPECT_EQ(repaired.NumVertices(), 8u);
  EXPECT_EQ(report.removed_degenerate_faces, 1);
  EXPECT_NEAR(ComputeMassProperties(repaired).volume, 0.001, 1e-12);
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

TEST(RepairMesh, OpenMeshStaysOpenAndSaysSoWithoutHoleFilling) {
  TriangleMesh box = testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1));
  box.faces.resize(10);
  MeshRepairOptions options;
  options.max_hole_fraction = 0.0;
  MeshRepairReport report;
  RepairMesh(box, options, &report);
  EXPECT_FALSE(report.topology.IsWatertight());
  EXPECT_GT(report.topology.boundary_edges, 0);
  EXPECT_NE(report.Summary().find("NOT watertight"), std::string::npos);
}

// A labelled box without one side (two of its twelve triangles): the hole of 4 edges is filled,
// the result is watertight with the box's volume, and the patch takes its neighbours' label.
TEST(RepairMesh, FillsABoxWithAMissingSide) {
  TriangleMesh box = testing::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1));
  box.part_names = {"body", "lid"};
  box.face_parts.assign(box.faces.size(), 1);
  box.faces.resize(10);
  box.face_parts.resize(10);
  MeshRepairReport report;
  const TriangleMesh filled = RepairMesh(box, MeshRepairOptions(), &report);
  EXPECT_TRUE(report.topology.IsWatertight()) << report.Summary();
  EXPECT_EQ(report.holes_filled, 1);
  EXPECT_EQ(report.holes_left, 0);
  EXPECT_NEAR(report.hole_area_added, 0.01, 1e-6);  // one 10 cm side
  EXPECT_NEAR(ComputeMassProperties(filled).volume, 1e-3, 1e-6);
  for (int part : filled.face_parts) EXPECT_EQ(part, 1);
  EXPECT_NE(report.Summary().find("filled 1 of 1 holes"), std::string::npos) << report.Summary();
}

// A cylinder (r 3 cm, h 10 cm, 32 segments) without its top cap: the 32-edge hole is filled, the
// volume is πr²h within the polygon's and the faired patch's error; with a limit below the hole's
// share of the edges it stays open and is counted as left.
TEST(RepairMesh, FillsAnOpenCylinderEndUnlessTheHoleIsTooLarge) {
  const int n = 32;
  const double r = 0.03, h = 0.1;
  TriangleMesh open;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * M_PI * k / n;
    open.vertices.emplace_back(r * std::cos(a), r * std::sin(a), 0.0);
    open.vertices.emplace_back(r * std::cos(a), r * std::sin(a), h);
  }
  open.vertices.emplace_back(0.0, 0.0, 0.0);  // the bottom cap's centre
  for (int k = 0; k < n; ++k) {
    const int b0 = 2 * k, t0 = 2 * k + 1, b1 = 2 * ((k + 1) % n), t1 = b1 + 1;
    open.faces.emplace_back(b0, b1, t1);
    open.faces.emplace_back(b0, t1, t0);
    open.faces.emplace_back(2 * n, b1, b0);
  }
  MeshRepairReport report;
  const TriangleMesh filled = RepairMesh(open, MeshRepairOptions(), &report);
  ASSERT_TRUE(report.topology.IsWatertight()) << report.Summary();
  EXPECT_EQ(report.holes_filled, 1);
  const double polygon_area = 0.5 * n * r * r * std::sin(2.0 * M_PI / n);
  EXPECT_NEAR(ComputeMassProperties(filled).volume, polygon_area * h, 0.05 * polygon_area * h);

  MeshRepairOptions strict;
  strict.max_hole_fraction = 0.1;  // the hole has 32 of 224 edges (14 %)
  RepairMesh(open, strict, &report);
  EXPECT_FALSE(report.topology.IsWatertight());
  EXPECT_EQ(report.holes_filled, 0);
  EXPECT_EQ(report.holes_left, 1);

  // The cap in edges: 31 leaves the 32-edge hole open, 32 fills it.
  MeshRepairOptions capped;
  capped.max_hole_edges = 31;
  RepairMesh(open, capped, &report);
  EXPECT_EQ(report.holes_left, 1);
  capped.max_hole_edges = 32;
  RepairMesh(open, capped, &report);
  EXPECT_EQ(report.holes_filled, 1);
  EXPECT_TRUE(report.topology.IsWatertight());
  capped.max_hole_edges = -1;
  EXPECT_THROW(RepairMesh(open, capped, &report), std::invalid_argument);
}

}  // namespace
}  // namespace gf
