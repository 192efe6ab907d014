#include "core/mesh_wrap.h"

#include "core/mesh_repair.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gf {
namespace {

// A closed UV sphere of radius r around c, its faces labelled `part`.
void AddSphere(const Eigen::Vector3d& c, double r, int part, TriangleMesh* mesh) {
  const int rings = 16, segments = 32;
  const int base = static_cast<int>(mesh->vertices.size());
  mesh->vertices.push_back(c + Eigen::Vector3d(0, 0, r));
  for (int i = 1; i < rings; ++i) {
    const double theta = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2.0 * M_PI * j / segments;
      mesh->vertices.push_back(c + r * Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                                       std::sin(theta) * std::sin(phi),
                                                       std::cos(theta)));
    }
  }
  mesh->vertices.push_back(c - Eigen::Vector3d(0, 0, r));
  const int south = static_cast<int>(mesh->vertices.size()) - 1;
  const auto ring = [&](int i, int j) { return base + 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) {
    mesh->faces.emplace_back(base, ring(1, j), ring(1, j + 1));
    mesh->faces.emplace_back(south, ring(rings - 1, j + 1), ring(rings - 1, j));
    for (int i = 1; i + 1 < rings; ++i) {
      mesh->faces.emplace_back(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      mesh->faces.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  }
  mesh->face_parts.resize(mesh->faces.size(), part);
}

// Two overlapping spheres (r 3 cm, centres 3 cm apart): each closed, together self-intersecting.
// The wrap is one watertight surface around their union, within the deviation limit, with both
// spheres' labels.
TEST(WrapMesh, WrapsTwoOverlappingSpheresIntoOneSurface) {
  TriangleMesh spheres;
  spheres.part_names = {"left", "right"};
  AddSphere(Eigen::Vector3d(-0.015, 0, 0), 0.03, 0, &spheres);
  AddSphere(Eigen::Vector3d(0.015, 0, 0), 0.03, 1, &spheres);
  MeshWrapReport report;
  const TriangleMesh wrap = WrapMesh(spheres, MeshWrapOptions(), &report);
  EXPECT_TRUE(report.accepted) << report.Summary();
  EXPECT_TRUE(ComputeTopology(wrap).IsWatertight());
  EXPECT_NEAR(report.alpha, 0.02 * 0.09, 1e-9);  // the largest side is 9 cm
  EXPECT_LE(report.deviation, 0.02 * 0.09);
  // The union of the spheres: 2·(4/3)πr³ less the lens, 0.98e-4 m³ (inscribed polygons a little
  // less, the offset a little more).
  const double r = 0.03, d = 0.03;
  const double lens = M_PI * (4 * r + d) * std::pow(2 * r - d, 2) / 12.0;
  const double expected = 2.0 * 4.0 / 3.0 * M_PI * r * r * r - lens;
  EXPECT_NEAR(ComputeMassProperties(wrap).volume, expected, 0.08 * expected);
  ASSERT_EQ(wrap.face_parts.size(), wrap.faces.size());
  int left = 0;
  for (int p : wrap.face_parts) left += p == 0;
  EXPECT_GT(left, 0);
  EXPECT_LT(left, static_cast<int>(wrap.faces.size()));
  EXPECT_NE(report.Summary().find("alpha-wrapped"), std::string::npos);
}

// One closed shell that crosses itself: a 4 cm cube whose top corner is pulled 6 cm down, through
// the bottom face. Basic repair keeps it closed and flags it; the wrap is one watertight surface
// within the deviation limit, and the Hausdorff distances are measured both ways.
TEST(WrapMesh, WrapsAShellThatCrossesItself) {
  const double s = 0.04;
  TriangleMesh folded;
  for (int k = 0; k < 8; ++k)
    folded.vertices.emplace_back(s * (k & 1), s * ((k >> 1) & 1), s * ((k >> 2) & 1));
  // Outward faces of the cube, two per side.
  const int quads[6][4] = {
      {0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    folded.faces.emplace_back(q[0], q[1], q[2]);
    folded.faces.emplace_back(q[0], q[2], q[3]);
  }
  folded.vertices[7].z() -= 1.5 * s;  // the corner (s, s, s) to (s, s, -s/2)
  MeshRepairReport repair;
  RepairMesh(folded, MeshRepairOptions(), &repair);
  ASSERT_TRUE(repair.topology.IsWatertight()) << repair.Summary();
  EXPECT_TRUE(repair.self_intersecting);

  MeshWrapReport report;
  const TriangleMesh wrap = WrapMesh(folded, MeshWrapOptions(), &report);
  EXPECT_TRUE(report.accepted) << report.Summary();
  EXPECT_TRUE(ComputeTopology(wrap).IsWatertight());
  EXPECT_GT(report.deviation, 0.5 * report.offset);  // the wrap lies about `offset` outside
  EXPECT_LE(report.deviation, MeshWrapOptions().max_deviation_fraction * 1.5 * s);
  EXPECT_GT(report.input_to_wrap, 0.0);
  // Its volume is the cube's minus the dent, plus the tip below: between half the cube and all.
  const double volume = ComputeMassProperties(wrap).volume;
  EXPECT_GT(volume, 0.5 * s * s * s);
  EXPECT_LT(volume, 1.2 * s * s * s);
  // The same mesh, the same verdict: the sampling is seeded.
  MeshWrapReport again;
  const TriangleMesh wrap_again = WrapMesh(folded, MeshWrapOptions(), &again);
  ASSERT_EQ(wrap_again.vertices.size(), wrap.vertices.size());
  for (size_t i = 0; i < wrap.vertices.size(); ++i)
    ASSERT_EQ(wrap_again.vertices[i], wrap.vertices[i]) << i;
  EXPECT_EQ(again.faces, report.faces);
  EXPECT_EQ(again.deviation, report.deviation);
  EXPECT_EQ(again.input_to_wrap, report.input_to_wrap);
}

// A tight limit refuses the wrap (the offset alone exceeds it); bad options name the field.
TEST(WrapMesh, RefusesAWrapBeyondTheDeviationLimit) {
  TriangleMesh sphere;
  AddSphere(Eigen::Vector3d::Zero(), 0.03, 0, &sphere);
  MeshWrapOptions tight;
  tight.max_deviation_fraction = 0.001;  // 0.06 mm, below the 0.3 mm offset
  MeshWrapReport report;
  WrapMesh(sphere, tight, &report);
  EXPECT_FALSE(report.accepted);
  EXPECT_NE(report.Summary().find("refused"), std::string::npos);
  MeshWrapOptions bad;
  bad.alpha_fraction = 0.0;
  try {
    WrapMesh(sphere, bad, &report);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wrap_alpha"), std::string::npos);
  }
}

}  // namespace
}  // namespace gf
